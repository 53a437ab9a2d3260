"""Contact models (report sec. 4.1, 6.1): one module per model, one registry.

``from dexlang.contacts import ContactSpec, contact_model`` - a :class:`ContactSpec` holds one
contact's model name and parameters; ``spec.kind`` is its :class:`ContactModel`, which declares
the contact matrix, the true and linearised constraints, the metric of its components and what
plans and the preview show.  Built in: :mod:`~dexlang.contacts.point` (P),
:mod:`~dexlang.contacts.point_friction` (PF), :mod:`~dexlang.contacts.soft_finger` (SF).
Adding one: ``docs/extending.md``.
"""

from dexlang.contacts import point, point_friction, soft_finger  # noqa: F401 - they register themselves
from dexlang.contacts.model import Cone, ContactModel, split_force
from dexlang.contacts.registry import (
    contact_model,
    contact_model_names,
    register_contact_model,
    unregister_contact_model,
)
from dexlang.contacts.spec import ContactSpec, contact_specs, omega_max

__all__ = [
    "Cone",
    "ContactModel",
    "ContactSpec",
    "contact_specs",
    "omega_max",
    "split_force",
    "contact_model",
    "contact_model_names",
    "register_contact_model",
    "unregister_contact_model",
]
