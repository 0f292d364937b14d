"""`scenegen match-real`: measure a set of real photos (camera, flight envelope, depth, brightness) and write a dataset
plan whose worlds and flights reproduce it, with the plan's own envelope beside the target's."""
