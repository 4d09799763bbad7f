"""The simulated world: plant models, sensors, fault injection and SimHal. Imports only hal."""
from sim.physical import PhysicalParams, PhysicalPlant
from sim.plant import IdentifiedPlant, PlantConfig, make_plant
from sim.simhal import SimHal
from sim.state import Plant, PlantState

__all__ = ["IdentifiedPlant", "PhysicalParams", "PhysicalPlant", "Plant", "PlantConfig",
           "PlantState", "SimHal", "make_plant"]
