"""Design spaces by variables, for any robot: each variable sets one field of the base design's
data (or several tied fields) from a real interval, an integer interval or a set of choices.

A decision vector holds one entry per variable: the real value, the integer (rounded by the
optimiser's repair), or the index of the choice (an integer in [0, n_choices − 1]).  Decoding
copies the base design's interchange data, writes each variable's value into its fields and
validates the result as a design of its family (`model.robots.design_from_data`): a vector
that makes an invalid design is kept, unusable, with the validation's first line as its reason
(a constraint violation, never an exception).
"""

from __future__ import annotations

import copy
import functools
import json
from dataclasses import dataclass

import numpy as np
from pydantic import TypeAdapter, ValidationError

from model import describe_validation_error
from model.parts import check_section
from model.robot.description import VALUES_CHECKED, RobotDescription
from model.robots import any_preset, design_from_data

from .spec import NamedDesignSpaceSpec, RunSpec

__all__ = ["NamedDesignSpace", "base_design_of", "resolve_path", "set_path"]


def base_design_of(spec: RunSpec):
    """The base design of a design space by variables: `robot` (a preset name of any family, or
    its data) or else the SMG `base_design`.  ValueError naming `robot` when it is unusable."""
    robot = spec.robot
    if robot is None:
        return any_preset("reference") if spec.base_design == "reference" else spec.base_design
    if isinstance(robot, str):
        try:
            return any_preset(robot)
        except KeyError as e:
            raise ValueError(f"robot: {e.args[0]}") from None
    try:
        return design_from_data(robot)
    except ValidationError as e:
        raise ValueError("robot." + describe_validation_error(e).splitlines()[0]) from None


@functools.cache
def _fields(name: str) -> TypeAdapter:
    """The validator of one field of `RobotDescription`: its type and constraints, under the
    model's configuration (no infinities or NaN)."""
    from typing import Annotated

    info = RobotDescription.model_fields[name]
    kind = Annotated[info.annotation, *info.metadata] if info.metadata else info.annotation
    return TypeAdapter(kind, config=RobotDescription.model_config)


def _key(container, part: str):
    if isinstance(container, list):
        if not part.lstrip("-").isdigit():
            raise KeyError(f"{part!r} is not a list index")
        i = int(part)
        if not 0 <= i < len(container):
            raise KeyError(f"index {i} is outside the list (length {len(container)})")
        return i
    if isinstance(container, dict):
        return part
    raise KeyError(f"{part!r}: the field above is a value, not an object or list")


def resolve_path(data, path: str, strict: bool = False):
    """The value at a dotted path (KeyError with what is missing); unless `strict`, the last key
    of an object may be absent (returned as None)."""
    parts = path.split(".")
    here = data
    for depth, part in enumerate(parts):
        k = _key(here, part)
        if isinstance(here, dict) and k not in here:
            if depth == len(parts) - 1 and not strict:
                return None
            raise KeyError(f"no field {part!r}; there are: {', '.join(sorted(map(str, here))) or 'none'}")
        here = here[k]
    return here


def set_path(data, path: str, value) -> None:
    """Write `value` at a dotted path of `data` in place."""
    parts = path.split(".")
    here = data
    for part in parts[:-1]:
        here = here[_key(here, part)]
    here[_key(here, parts[-1])] = value


@dataclass
class NamedDesignSpace:
    """Bounds, variable kinds and decoding of a design space by variables (see the module doc)."""

    spec: NamedDesignSpaceSpec
    base: object

    def __post_init__(self):
        self.base_data = self.base.to_interchange()
        if self.spec.fixed:
            for path, value in self.spec.fixed.items():
                try:
                    resolve_path(self.base_data, path)
                    set_path(self.base_data, path, copy.deepcopy(value))
                except KeyError as e:
                    raise ValueError(f"design_space.fixed.{path}: {e.args[0]}") from None
            try:
                self.base = design_from_data(self.base_data)
            except ValidationError as e:
                raise ValueError("design_space.fixed: the base design with them is invalid: "
                                 + describe_validation_error(e).splitlines()[0]) from None
            self.base_data = self.base.to_interchange()
        full = self.base.model_dump(mode="json")  # (fields left at None are absent from the interchange data)
        self.names = [v.label for v in self.spec.variables]
        lo, hi, integer = [], [], []
        for i, v in enumerate(self.spec.variables):
            for t in v.targets:
                try:
                    if resolve_path(self.base_data, t) is None and resolve_path(full, t, strict=True) is None:
                        pass  # an optional field the base design leaves unset
                except KeyError as e:
                    raise ValueError(f"design_space.variables.{i}.path: {t!r}: {e.args[0]}") from None
            if v.bounds is not None:
                lo.append(v.bounds[0])
                hi.append(v.bounds[1])
                integer.append(False)
            elif v.integer is not None:
                lo.append(float(v.integer[0]))
                hi.append(float(v.integer[1]))
                integer.append(True)
            else:
                for k, choice in enumerate(v.choices):  # each choice must make a design on its own
                    data = copy.deepcopy(self.base_data)
                    for t in v.targets:
                        set_path(data, t, copy.deepcopy(choice))
                    try:
                        design_from_data(data)
                    except ValidationError as e:
                        raise ValueError(f"design_space.variables.{i}.choices.{k}: not a value of {v.label!r}: "
                                         + describe_validation_error(e).splitlines()[0]) from None
                    except ValueError as e:
                        raise ValueError(f"design_space.variables.{i}.choices.{k}: {e}") from None
                lo.append(0.0)
                hi.append(float(len(v.choices) - 1))
                integer.append(True)
        self.xl = np.array(lo, dtype=float)
        self.xu = np.array(hi, dtype=float)
        self.integer = np.array(integer, dtype=bool)
        self.fixed = self.xl == self.xu  # one choice, or an integer interval of one value
        self.by_values = self._by_values()

    def _by_values(self) -> bool:
        """Whether every design of the space is the base description with other numbers for its
        parameters and other section fields: then a population's value checks run over the
        stacked parameters at once (`RobotDescription.value_failures`) and each design's
        validation checks its sections alone (the structure is the base's, already validated)."""
        if not isinstance(self.base, RobotDescription):
            return False
        for v in self.spec.variables:
            for t in v.targets:
                parts = t.split(".")
                if parts[0] == "sections" and len(parts) >= 3 and parts[1] in self.base.sections:
                    continue
                if parts[0] != "parameters" or len(parts) != 2 or parts[1] not in self.base.parameters:
                    return False
                if v.choices is not None and not all(type(c) in (int, float) for c in v.choices):
                    return False
        return True

    @property
    def n_var(self) -> int:
        return self.xl.size

    def repair(self, x: np.ndarray) -> np.ndarray:
        """Clip to the bounds and round the integer and choice variables."""
        x = np.clip(np.asarray(x, dtype=float), self.xl, self.xu)
        x[..., self.integer] = np.rint(x[..., self.integer])
        return x

    def values(self, row) -> list:
        """Each variable's value for one (repaired) decision vector: float, int or the choice."""
        out = []
        for v, xi in zip(self.spec.variables, row):
            if v.bounds is not None:
                out.append(float(xi))
            elif v.integer is not None:
                out.append(int(xi))
            else:
                out.append(copy.deepcopy(v.choices[int(xi)]))
        return out

    def data_of(self, row) -> dict:
        """The interchange data of one decision vector (no validation): the base data with the
        containers along each variable's path copied (the rest shared, never written)."""
        data = dict(self.base_data)
        copied = {id(data)}
        for v, value in zip(self.spec.variables, self.values(row)):
            for t in v.targets:
                parts = t.split(".")
                here = data
                for part in parts[:-1]:
                    k = _key(here, part)
                    child = here[k]
                    if id(child) not in copied:
                        child = dict(child) if isinstance(child, dict) else list(child)
                        here[k] = child
                        copied.add(id(child))
                    here = child
                here[_key(here, parts[-1])] = copy.deepcopy(value)
        return data

    def decode(self, x) -> tuple[list, np.ndarray, np.ndarray]:
        """Designs of a population x (n, n_var): (the usable designs, the index of each in x, a
        reason per row of x ('' for usable))."""
        x = self.repair(np.atleast_2d(np.asarray(x, dtype=float)))
        designs, index = [], []
        reason = np.full(len(x), "", dtype=object)
        datas = [self.data_of(row) for row in x]
        checked = np.zeros(len(x), dtype=bool)
        if self.by_values and len(x):
            params = {k: np.array([d["parameters"][k] for d in datas], dtype=float) for k in self.base.parameters}
            checked = ~self.base.value_failures(params, len(x))
        for i, data in enumerate(datas):
            try:
                if checked[i]:
                    designs.append(self._with_values(data))
                else:  # every check, naming the first that fails
                    designs.append(design_from_data(data))
                index.append(i)
            except ValidationError as e:
                reason[i] = "invalid design: " + describe_validation_error(e).splitlines()[0]
            except ValueError as e:
                reason[i] = f"invalid design: {e}"
        return designs, np.array(index, dtype=int), reason

    def _with_values(self, data: dict) -> RobotDescription:
        """The design of a space by values whose stacked value checks passed: the design
        ``RobotDescription.model_validate(data, context={VALUES_CHECKED: True})`` gives, made as the
        base design with its parameters and varied sections validated as those fields (every other
        field of `data` is the base's own) and the varied sections checked as that validation checks
        every section (`model.parts.check_section`); any failure is left to that validation, for its
        error naming the field."""
        try:
            params = _fields("parameters").validate_python(data["parameters"])
            sections = dict(self.base.sections)
            varied = {k: data["sections"][k] for k in self._varied_sections}
            sections.update(_fields("sections").validate_python(varied))
            for k in self._varied_sections:  # (the others are the validated base's)
                check_section(sections[k], self.base.materials, f"sections.{k}")
            return self.base.model_copy(update={"parameters": params, "sections": sections})
        except (ValidationError, ValueError):
            return RobotDescription.model_validate(data, context={VALUES_CHECKED: True})

    @functools.cached_property
    def _varied_sections(self) -> list[str]:
        """The sections whose fields a variable sets (a space by values)."""
        return sorted({t.split(".")[1] for v in self.spec.variables for t in v.targets if t.startswith("sections.")})

    def describe(self, x) -> list[dict]:
        """Each row's variables by name (choices as their values; lists as JSON text)."""
        rows = []
        for row in self.repair(np.atleast_2d(np.asarray(x, dtype=float))):
            vals = self.values(row)
            rows.append({n: (json.dumps(v) if isinstance(v, (list, dict)) else v) for n, v in zip(self.names, vals)})
        return rows
