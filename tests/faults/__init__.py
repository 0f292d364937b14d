"""The fault-injection suite: kills, full disks, bad inputs, reruns that must give identical files."""
