"""The simulated world: plant models, sensors, fault injection and SimHal. Imports only hal."""
from sim.plant import IdentifiedPlant, PlantConfig, PlantState
from sim.simhal import SimHal

__all__ = ["IdentifiedPlant", "PlantConfig", "PlantState", "SimHal"]
