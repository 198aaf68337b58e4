"""Plants by name: the one place where ``"paper"`` and ``"full"`` become plants."""

from __future__ import annotations

from ..enums import PlantKind, parse_enum
from ..errors import ParameterError
from .full_plant import FullPlant
from .plant import PaperPlant, Plant

__all__ = ["make_plant"]


def make_plant(plant: Plant | str | None) -> Plant:
    """A plant from its name (:class:`~pinuam.enums.PlantKind`) or instance; default paper.

    Raises:
        ParameterError: an unknown plant name, or not a :class:`Plant`.
    """
    if plant is None:
        return PaperPlant()
    if isinstance(plant, Plant):
        return plant
    if not isinstance(plant, str):
        raise ParameterError(f"plant must be a Plant or a name, got {type(plant).__name__}")
    if parse_enum(PlantKind, plant, "plant") is PlantKind.FULL:
        return FullPlant()
    return PaperPlant()
