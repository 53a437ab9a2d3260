"""One contact's parameters (report sec. 4.1): the model's name, friction coefficients, ``fmax``.

A spec names its model; :attr:`ContactSpec.kind` finds the :class:`~dexlang.contacts.model.ContactModel`
in the registry (so this module sits above both).
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import TYPE_CHECKING

from msgspec import Struct
from msgspec.structs import replace

from dexlang.contacts.model import ContactModel
from dexlang.contacts.registry import contact_model

if TYPE_CHECKING:
    from dexlang.compiled.ir import GraspDef

__all__ = ["ContactSpec", "contact_specs", "omega_max"]


class ContactSpec(Struct, frozen=True):
    """One finger contact (report sec. 4.1): its model's name and parameters (SI).

    ``mu`` the tangential Coulomb coefficient ``mu_t`` (true cone); ``mu_n`` (m) the torsion
    coefficient, ``|m_z| <= mu_n |f_z|`` (models with a torsion only); ``f_max`` (N) the largest
    normal force the finger may apply; ``finger`` the finger's name, for messages.
    """

    model: str
    mu: float
    mu_n: float
    f_max: float
    finger: str = ""

    def __post_init__(self) -> None:
        self.kind.validate(self)

    @property
    def kind(self) -> ContactModel:
        """The registered :class:`ContactModel` named ``model``."""
        return contact_model(self.model)

    @property
    def cmod(self) -> int:
        """``cmod_i``: the number of transmitted components."""
        return self.kind.cmod

    def scaled(self, *, friction: float = 1.0, force: float = 1.0) -> ContactSpec:
        """The same contact with every friction coefficient times ``friction`` and ``f_max``
        times ``force`` (the advice "more friction" / "more force" is verified with these)."""
        return replace(self, mu=self.mu * friction, mu_n=self.mu_n * friction, f_max=self.f_max * force)


def omega_max(specs: Sequence[ContactSpec]) -> float:
    """``Omega_max = sum_i sqrt((mu_i f_max,i)^2 + f_max,i^2)`` of sec. 5 (N)."""
    return float(sum(s.kind.longest_force(s) for s in specs))


def contact_specs(grasp: GraspDef) -> tuple[ContactSpec, ...]:
    """The force core's contact specs of a grasp, in its contacts' order."""
    return tuple(ContactSpec(c.model, c.mu, c.mu_n, c.f_max, c.finger) for c in grasp.contacts)
