"""WorldConfig: the settings of the world generators, with defaults; a TOML [world] table narrows them."""

from __future__ import annotations

from dataclasses import asdict, dataclass, field, fields

from scenegen.errors import UserError


# the rural landscapes a seed may draw instead of arable farmland (scenegen/worlds/fields.py LANDSCAPES)
LANDSCAPE_PROBABILITIES = ("pasture_probability", "woodland_probability", "parkland_probability",
                           "forest_probability", "construction_probability")


def _range(low, high):
    return field(default_factory=lambda: [low, high])


# [world] settings added after worlds were rendered without them, and their defaults: a world's spec (and so its
# content hash, the scene hash that a resumed sequence is checked against) records them only when they differ from
# the default, so that every world built before they existed keeps its hash (render/config.py leaves them out of
# a sequence's fingerprint likewise).
SETTINGS_ADDED_LATER = {"crown_shading": 0.0}


def recorded_settings(cfg: "WorldConfig") -> dict:
    """cfg as a world's spec records it (SETTINGS_ADDED_LATER left out at their defaults)."""
    return {k: v for k, v in asdict(cfg).items()
            if not (k in SETTINGS_ADDED_LATER and v == SETTINGS_ADDED_LATER[k])}


@dataclass
class WorldConfig:
    """Generator settings. Every ``[low, high]`` list is a range the seed draws from (uniformly)."""

    size_m: float = 600.0                      # side of the square world, centred on the origin
    rural_grid_m: float = 2.5                  # terrain vertex spacing, rural
    urban_grid_m: float = 4.0                  # terrain vertex spacing, urban (street edges snap to it)
    height_cell_m: float = 2.0                 # HeightGrid cell size (<= 2 m)

    # sun, sky, weather
    sun_elevation_deg: list[float] = _range(25.0, 70.0)
    sun_azimuth_deg: list[float] = _range(0.0, 360.0)
    overcast_probability: float = 0.25
    haze_probability: float = 0.8
    rain_probability: float = 0.1
    haze_distance_m: list[float] = _range(1500.0, 6000.0)   # 1/e distance: visibility about 3x this
    # a clear sky's brightness against the sun, times the calibrated default (render/blender/world.py: about a fifth of
    # the light on level ground); drawn with the turbidity, since hazier air makes a brighter sky. More fills shadows.
    clear_sky_strength: list[float] = _range(1.0, 1.0)

    # rural
    rural_relief_m: list[float] = _range(6.0, 35.0)      # peak-to-peak terrain height
    field_size_m: list[float] = _range(45.0, 150.0)
    farmsteads: list[int] = _range(1, 3)
    ponds: list[int] = _range(1, 3)
    woodland_fraction: list[float] = _range(0.05, 0.25)  # share of fields that are woods (arable land)
    pasture_probability: float = 0.3     # grassland, woods on a quarter to two fifths, scattered farms
    woodland_probability: float = 0.2    # mostly wooded, with grass clearings
    parkland_probability: float = 0.0    # mown meadows in broadleaf woods: paths, avenues, lone trees, a riding ring
    forest_probability: float = 0.0      # a continuous canopy over three quarters or more, with clearings
    construction_probability: float = 0.0   # an earthworks site: bare earth, haul roads, spoil heaps, pipes, machines
    # a lower storey of leaves under every wood's crowns (scenegen.worlds.canopy): the gaps between crowns show lit
    # leaves instead of the dark floor, as woods in leaf do from the air. Draws no random number: a world keeps its land
    canopy_fill: bool = False
    # share of each leaf cluster's shading normal taken from its whole crown (scenegen.worlds.trees): 0 lights every
    # cluster as a ball of its own (a crown of bright and dark clumps), 1 lights the crown as one. Draws nothing.
    crown_shading: float = 0.0
    copses: list[int] = _range(4, 10)                    # small clusters of trees on meadows
    single_trees: list[int] = _range(20, 60)

    # urban
    urban_relief_m: list[float] = _range(0.0, 4.0)
    block_size_m: list[float] = _range(56.0, 132.0)
    storeys: list[int] = _range(2, 24)
    storey_height_m: list[float] = _range(3.0, 3.6)
    parked_car_probability: float = 0.55
    driving_cars_per_km: list[float] = _range(15.0, 40.0)

    def __post_init__(self):
        for f in fields(self):
            value = getattr(self, f.name)
            if isinstance(value, list):
                if len(value) != 2 or value[0] > value[1]:
                    raise UserError(f"world setting {f.name} = {value} must be a range [low, high] with low <= high")
        for name in ("overcast_probability", "haze_probability", "rain_probability", "parked_car_probability",
                     *LANDSCAPE_PROBABILITIES):
            if not 0.0 <= getattr(self, name) <= 1.0:
                raise UserError(f"world setting {name} = {getattr(self, name)} must be a probability in [0, 1]")
        if sum(getattr(self, name) for name in LANDSCAPE_PROBABILITIES) > 1.0 + 1e-9:
            raise UserError(f"world settings {' + '.join(LANDSCAPE_PROBABILITIES)} must not exceed 1 "
                            "(arable land takes what is left)")
        if not 0.0 <= self.crown_shading <= 1.0:
            raise UserError(f"world setting crown_shading = {self.crown_shading} must be between 0 and 1")
        if self.clear_sky_strength[0] <= 0.0:
            raise UserError(f"world setting clear_sky_strength = {self.clear_sky_strength} must be above 0")
        if self.size_m < 400.0:
            raise UserError(f"world setting size_m = {self.size_m} is too small; use at least 400 m")
        if not 0.0 < self.height_cell_m <= 2.0:
            raise UserError(f"world setting height_cell_m = {self.height_cell_m} must be in (0, 2] metres")
        for name in ("rural_grid_m", "urban_grid_m"):
            if not 1.0 <= getattr(self, name) <= 8.0:
                raise UserError(f"world setting {name} = {getattr(self, name)} must be between 1 and 8 metres")
        if self.storeys[0] < 1:
            raise UserError(f"world setting storeys = {self.storeys} must start at 1 or more")
        if not (0.0 <= self.sun_elevation_deg[0] and self.sun_elevation_deg[1] <= 90.0):
            raise UserError(f"world setting sun_elevation_deg = {self.sun_elevation_deg} must lie within [0, 90]")
        if self.block_size_m[0] < 32.0:
            raise UserError(f"world setting block_size_m = {self.block_size_m} must start at 32 m or more")
        if self.field_size_m[0] < 20.0:
            raise UserError(f"world setting field_size_m = {self.field_size_m} must start at 20 m or more")


def single_landscape(name: str) -> WorldConfig:
    """Settings under which every rural world draws the landscape `name` ("arable": none of the others)."""
    if name != "arable" and f"{name}_probability" not in LANDSCAPE_PROBABILITIES:
        names = ", ".join(["arable"] + [p.removesuffix("_probability") for p in LANDSCAPE_PROBABILITIES])
        raise UserError(f"unknown landscape {name!r}; choose one of {names}")
    return WorldConfig(**{p: float(p == f"{name}_probability") for p in LANDSCAPE_PROBABILITIES})
