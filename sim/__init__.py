"""The simulated world: the plant file (plant_file), the plant models (plant, physical),
sensors, fault injection and SimHal. Imports only hal and common."""
from sim.physical import PhysicalPlant
from sim.physical_params import PhysicalParams
from sim.plant import IdentifiedPlant, make_plant
from sim.plant_file import PlantConfig, load_plant
from sim.simhal import SimHal
from sim.state import Plant, PlantState

__all__ = ["IdentifiedPlant", "PhysicalParams", "PhysicalPlant", "Plant", "PlantConfig",
           "PlantState", "SimHal", "load_plant", "make_plant"]
