"""The states of a compiled step's parts, as one object a compiled call takes.

Calling compiled code from Python costs a type check per argument, and a tuple of
many arrays is checked element by element (microseconds).  A :class:`CompiledParts`
holds the whole tuple behind one reference, so a step's call costs the same however
many arrays its parts keep.  The arrays are shared, not copied: what a step writes
into them, Python reads.
"""

from __future__ import annotations

from numba import typeof, types
from numba.experimental import structref

from flightfaux.jit import compose


@structref.register
class CompiledPartsType(types.StructRef):
    def preprocess_fields(self, fields):
        return tuple((name, types.unliteral(typ)) for name, typ in fields)


class CompiledParts(structref.StructRefProxy):
    """The states of a step's plant, reference, policy and recorder behind one reference."""


structref.define_boxing(CompiledPartsType, CompiledParts)


def _new(parts_type, plant, reference, policy, recorder):
    holder = structref.new(parts_type)
    holder.plant = plant
    holder.reference = reference
    holder.policy = policy
    holder.recorder = recorder
    return holder


def structure(parts) -> CompiledParts:
    """``parts`` (plant, reference, policy, recorder: tuples of arrays) as one reference, whose
    fields a compiled step reads as it would the tuple's."""
    fields = [(name, typeof(getattr(parts, name)))
              for name in ("plant", "reference", "policy", "recorder")]
    parts_type = CompiledPartsType(fields)
    # One constructor per type: its cache entry holds this type's signature alone.
    new = compose(_new, compiled=True, key=str(parts_type))
    return new(parts_type, parts.plant, parts.reference, parts.policy, parts.recorder)
