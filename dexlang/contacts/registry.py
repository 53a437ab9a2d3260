"""The registry of contact models: ``register_contact_model`` and ``contact_model``.

The built-in models (P, PF, SF) register themselves when :mod:`dexlang.contacts` is imported;
a model defined elsewhere (a plug-in, a test) calls :func:`register_contact_model` once, and
from then on the language accepts ``model NAME``, the force core builds its rows and the plan
and preview show it.
"""

from __future__ import annotations

from dexlang.contacts.model import ContactModel

__all__ = ["register_contact_model", "unregister_contact_model", "contact_model", "contact_model_names"]

_MODELS: dict[str, ContactModel] = {}


def register_contact_model(model: ContactModel) -> ContactModel:
    """Make ``model`` known by its name (returns it, so it can be used as ``X = register(...)``)."""
    known = _MODELS.get(model.name)
    if known is not None and type(known) is not type(model):
        raise ValueError(f"a contact model named {model.name!r} is registered already")
    _MODELS[model.name] = model
    return model


def unregister_contact_model(name: str) -> None:
    """Forget a plug-in model (e.g. when a test that registered it ends); built-in models, the
    ones defined in this package, stay."""
    model = _MODELS.get(name)
    if model is not None and type(model).__module__.startswith(f"{__package__}."):
        raise ValueError(f"{name!r} is a built-in contact model")
    _MODELS.pop(name, None)


def contact_model(name: str) -> ContactModel:
    """The registered model called ``name`` (``ValueError`` for an unknown one)."""
    try:
        return _MODELS[name]
    except KeyError:
        known = ", ".join(contact_model_names())
        raise ValueError(f"unknown contact model {name!r}; expected one of {known}") from None


def contact_model_names() -> tuple[str, ...]:
    """The names of every registered model, in registration order."""
    return tuple(_MODELS)
