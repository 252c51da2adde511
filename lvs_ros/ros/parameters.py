"""Declarative node parameters: one schema per node, in the spirit of generate_parameter_library.

A Schema is the ordered list of a node's ParamSpecs (name, type, default, unit, description,
range or choices, array length, dynamic). From it:

- `declare(node, schema)` declares every parameter with a ParameterDescriptor (description with
  the unit, FloatingPointRange / IntegerRange, read_only unless dynamic), so that rclpy itself
  refuses an out-of-range or read-only `set_parameters`; it refuses at start-up, with one
  ParameterError, a value out of range, of the wrong type or length, or a name the node does
  not declare (a misspelt `gian:` in the --params-file or `-p`), naming the nearest declared
  name; it keeps run-time changes validated (pre-set: int -> double; on-set: type, range,
  choices, length, finiteness, cross-checks, non-dynamic refused) and hands the new values to
  an on_change hook. `bound.values` is the typed, frozen values object nodes and core read.
- `check_yaml(path, schema)` checks a config file (`<node>: ros__parameters: {...}`): declared
  names only, valid values, every key documented by a comment above it;
  `with_schema_lines` / `stale_schema_lines` write and check each key's `#:` comment (type,
  unit, range) from the schema (`python -m lvs_ros.ros.config_comments`).
- `specs_from_dataclass(ServoParams, gain=dict(...), ...)`: the specs of a core dataclass's
  fields, their defaults read from the dataclass (the core keeps its defaults, without rclpy);
  `schema.build(ServoParams, values)` makes the dataclass from the values.

The pure part (ParamSpec, Range, Schema.validate, check_yaml) needs no rclpy context.
"""
from __future__ import annotations

import dataclasses
import difflib
import math
import pathlib
import re
from typing import Any, Callable, Iterable, Mapping, Sequence

# Types as generate_parameter_library and ROS name them: scalar -> (python type, ROS type name)
SCALARS = {"bool": bool, "int": int, "double": float, "string": str}
TYPES = tuple(SCALARS) + tuple(f"{t}_array" for t in SCALARS)
INT64 = (-2 ** 63, 2 ** 63 - 1)

# Parameters that rclpy itself declares on every node (and the prefix of the QoS overrides it
# declares when a publisher or subscription takes qos_overriding_options): never "unknown".
BUILTIN = {"use_sim_time": "bool", "start_type_description_service": "bool"}
BUILTIN_PREFIXES = ("qos_overrides.",)


class ParameterError(ValueError):
    """A parameter value or name a node cannot run with; str() is one line naming the
    parameter, the value and what is allowed."""

    def __init__(self, message: str, name: str | None = None, value: Any = None):
        super().__init__(message)
        self.name, self.value = name, value


def _num(x: float) -> str:
    return f"{x:.6g}" if isinstance(x, float) else str(x)


@dataclasses.dataclass(frozen=True)
class Range:
    """An interval of numbers; None: unbounded on that side. step as rclpy's ranges: the
    value minus min is a multiple of step (0: any). Build with Range.gt(0), Range.ge(1),
    Range.closed(0, 179), Range.open(0, math.pi), ..."""
    min: float | None = None
    max: float | None = None
    min_inclusive: bool = True
    max_inclusive: bool = True
    step: float = 0

    @classmethod
    def gt(cls, x): return cls(min=x, min_inclusive=False)

    @classmethod
    def ge(cls, x): return cls(min=x)

    @classmethod
    def lt(cls, x): return cls(max=x, max_inclusive=False)

    @classmethod
    def le(cls, x): return cls(max=x)

    @classmethod
    def closed(cls, a, b, step=0): return cls(a, b, True, True, step)

    @classmethod
    def open(cls, a, b): return cls(a, b, False, False)

    def __post_init__(self):
        if self.min is not None and self.max is not None and self.min > self.max:
            raise ValueError(f"empty range {self}")
        if self.step and (self.min is None or self.max is None):
            raise ValueError("a range with a step needs both bounds (rclpy counts steps from min)")

    def contains(self, x) -> bool:
        if self.min is not None and (x < self.min or (x == self.min and not self.min_inclusive)):
            return False
        if self.max is not None and (x > self.max or (x == self.max and not self.max_inclusive)):
            return False
        if self.step:
            k = round((x - self.min) / self.step)
            return math.isclose(self.min + k * self.step, x, rel_tol=1e-6, abs_tol=1e-12)
        return True

    def __str__(self) -> str:
        if self.min is not None and self.max is not None:
            text = (("[" if self.min_inclusive else "(") + f"{_num(self.min)}, {_num(self.max)}"
                    + ("]" if self.max_inclusive else ")"))
            return text + (f" in steps of {_num(self.step)}" if self.step else "")
        if self.min is not None:
            return (">= " if self.min_inclusive else "> ") + _num(self.min)
        if self.max is not None:
            return ("<= " if self.max_inclusive else "< ") + _num(self.max)
        return "any value"

    def phrase(self) -> str:
        """As in "must be in [0, 179]", "must be > 0"."""
        return ("in " if self.min is not None and self.max is not None else "") + str(self)

    def ros_range(self, integer: bool):
        """The closure of this range as rclpy's IntegerRange / FloatingPointRange (both
        inclusive; an open bound is refused by the on-set callback instead)."""
        from rcl_interfaces.msg import FloatingPointRange, IntegerRange
        if integer:
            lo = INT64[0] if self.min is None else math.ceil(self.min)
            hi = INT64[1] if self.max is None else math.floor(self.max)
            return IntegerRange(from_value=int(lo), to_value=int(hi), step=int(self.step or 1))
        lo = -math.inf if self.min is None else float(self.min)
        hi = math.inf if self.max is None else float(self.max)
        return FloatingPointRange(from_value=lo, to_value=hi, step=float(self.step))


@dataclasses.dataclass(frozen=True)
class ParamSpec:
    """One parameter of a node.

    type: bool | int | double | string | <those>_array. range: the value (a scalar) or every
    element (an array); element_ranges: one Range per position of a fixed-length array (e.g.
    HSV: h 0..179, s and v 0..255). choices: the allowed values (of the scalar or of every
    element). length: fixed array length. Arrays hold at least one element (rclpy 7.1.6
    cannot declare an empty typed array: it takes [] for a byte array). dynamic: may change
    while the node runs (applied by the node's on_change hook); otherwise read_only.
    int_as_string: a string parameter that also takes an integer (`-p left_device:=0`) as
    its decimal text. Doubles are always finite. field: the core dataclass field this
    parameter fills (set by specs_from_dataclass; it may differ from the name)."""
    name: str
    type: str
    default: Any
    description: str
    unit: str = ""
    range: Range | None = None
    element_ranges: tuple[Range, ...] | None = None
    choices: tuple | None = None
    length: int | None = None
    not_empty: bool = False
    dynamic: bool = False
    int_as_string: bool = False
    field: str = ""             # the core dataclass field it fills (specs_from_dataclass)

    def __post_init__(self):
        if self.type not in TYPES:
            raise ValueError(f"{self.name}: type {self.type!r} is not one of {', '.join(TYPES)}")
        if self.element_ranges is not None:
            if not self.is_array:
                raise ValueError(f"{self.name}: element_ranges is for arrays")
            object.__setattr__(self, "element_ranges", tuple(self.element_ranges))
            if self.length is None:
                object.__setattr__(self, "length", len(self.element_ranges))
            if len(self.element_ranges) != self.length:
                raise ValueError(f"{self.name}: {len(self.element_ranges)} element ranges, length {self.length}")
        if self.choices is not None:
            object.__setattr__(self, "choices", tuple(self.choices))
        if self.length is not None and (not self.is_array or self.length < 1):
            raise ValueError(f"{self.name}: length is for arrays, and at least 1")
        if (self.range or self.element_ranges) and self.scalar_type not in ("int", "double"):
            raise ValueError(f"{self.name}: a range is for int and double parameters")
        # the default obeys its own spec (a schema with a bad default fails at import)
        object.__setattr__(self, "default", validate_value(self, self.default))

    @property
    def is_array(self) -> bool:
        return self.type.endswith("_array")

    @property
    def scalar_type(self) -> str:
        return self.type[:-len("_array")] if self.is_array else self.type

    @property
    def read_only(self) -> bool:
        return not self.dynamic

    def constraints(self) -> str:
        """What the value must be, in words ("3 elements, each > 0 [rad/s]")."""
        parts = []
        unit = f" [{self.unit}]" if self.unit else ""
        if self.is_array:
            parts.append(f"{self.length} elements" if self.length else "at least 1 element")
        each = "each " if self.is_array else ""
        if self.element_ranges:
            parts.append("elements in " + ", ".join(str(r) for r in self.element_ranges) + unit)
        elif self.range:
            parts.append(f"{each}{self.range.phrase()}{unit}")
        if self.choices:
            parts.append(f"{each}one of " + ", ".join(repr(c) for c in self.choices))
        if self.not_empty:
            parts.append(f"{each}not empty")
        if self.scalar_type == "double":
            parts.append(f"{each}finite")
        return ", ".join(parts)

    def ros_description(self) -> str:
        return self.description + (f" [{self.unit}]" if self.unit else "")


def _type_name(t: str) -> str:
    return {"bool": "a bool (true | false)", "int": "an integer", "double": "a number",
            "string": "a string"}[t]


def coerce(spec: ParamSpec, value):
    """The value as the spec's type where that is lossless and unambiguous: an integer for a
    double (YAML `gain: 4`, `-p rate_hz:=30`), integers in a double array, an integer for an
    int_as_string string, a tuple for a list; anything else unchanged (validate refuses it)."""
    def one(v, t):
        if t == "double" and isinstance(v, int) and not isinstance(v, bool):
            return float(v)
        if t == "string" and spec.int_as_string and isinstance(v, int) and not isinstance(v, bool):
            return str(v)
        return v
    if spec.is_array:
        if value is None:          # rcl reads an empty YAML list as NOT_SET
            return ()
        if isinstance(value, (list, tuple)) or type(value).__name__ == "array":
            return tuple(one(v, spec.scalar_type) for v in value)
        return value
    return one(value, spec.type)


def validate_value(spec: ParamSpec, value):
    """The value, coerced and checked against the spec (arrays as tuples); ParameterError
    naming the parameter, the value and what is allowed otherwise."""
    value = coerce(spec, value)
    shown = list(value) if isinstance(value, tuple) else value

    def fail(why):
        why = why if why[:1] in (":", " ") else " " + why
        raise ParameterError(f"parameter {spec.name} = {shown!r}{why}", spec.name, shown)

    def check(v, t, rng, where):
        # where: "" for a scalar, "element k" for an array's k-th element
        subject = f": {where} ({v!r})" if where else ""
        py = SCALARS[t]
        if not isinstance(v, py) or (py is int and isinstance(v, bool)):
            fail(f"{subject} is not {_type_name(t)}")
        if t == "double" and not math.isfinite(v):
            fail(f"{subject} is not finite")
        if rng is not None and not rng.contains(v):
            unit = f" [{spec.unit}]" if spec.unit else ""
            fail(f"{subject} is out of range: must be {rng.phrase()}{unit}")
        if spec.choices is not None and v not in spec.choices:
            near = nearest(str(v), [str(c) for c in spec.choices])
            fail(f"{subject} is not one of " + ", ".join(repr(c) for c in spec.choices)
                 + (f" (nearest: {near!r})" if near else ""))
        if spec.not_empty and t == "string" and not v.strip():
            fail(f"{subject} is empty")

    if spec.is_array:
        if not isinstance(value, tuple):
            fail(f"is not an array of {spec.scalar_type}")
        if not value:
            fail("is empty: needs " + (f"{spec.length} elements" if spec.length else "at least 1 element"))
        if spec.length is not None and len(value) != spec.length:
            fail(f"has {len(value)} elements, needs {spec.length}")
        for k, v in enumerate(value):
            rng = spec.element_ranges[k] if spec.element_ranges else spec.range
            check(v, spec.scalar_type, rng, f"element {k}")
    else:
        check(value, spec.type, spec.range, "")
    return value


def nearest(name: str, names: Iterable[str]) -> str | None:
    """The name most like `name`, case aside (difflib's similarity ratio), or None if there
    is none."""
    names = list(names)
    lower = {}
    for n in names:
        lower.setdefault(n.lower(), n)
    best = difflib.get_close_matches(name.lower(), list(lower), n=1, cutoff=0.0)
    return lower[best[0]] if best else None


@dataclasses.dataclass(frozen=True)
class Check:
    """A rule over several parameters (e.g. an HSV range's low <= high): fn(*values) raises
    ValueError (or TypeError) when they do not go together."""
    names: tuple[str, ...]
    fn: Callable[..., Any]

    def run(self, values: Mapping[str, Any]) -> None:
        try:
            self.fn(*(values[n] for n in self.names))
        except (TypeError, ValueError) as exc:
            shown = ", ".join(f"{n} = {_show(values[n])}" for n in self.names)
            raise ParameterError(f"parameters {shown}: {exc}", self.names[0], None) from None


def _show(v):
    return repr(list(v) if isinstance(v, tuple) else v)


class Schema:
    """The ordered ParamSpecs of one node, with the rules between them."""

    def __init__(self, node: str, specs: Iterable[ParamSpec], checks: Iterable[Check] = ()):
        self.node = node
        self.specs: dict[str, ParamSpec] = {}
        for spec in specs:
            if spec.name in self.specs:
                raise ValueError(f"{node}: parameter {spec.name} twice in the schema")
            self.specs[spec.name] = spec
        self.checks = tuple(checks)
        for check in self.checks:
            missing = [n for n in check.names if n not in self.specs]
            if missing:
                raise ValueError(f"{node}: check over undeclared {missing}")
        self.values_type = _values_type(node, list(self.specs.values()))
        self.validate({})   # the defaults go together

    def __iter__(self):
        return iter(self.specs.values())

    def __len__(self):
        return len(self.specs)

    def __contains__(self, name):
        return name in self.specs

    def __getitem__(self, name) -> ParamSpec:
        return self.specs[name]

    @property
    def names(self) -> list[str]:
        return list(self.specs)

    def nearest(self, name: str) -> str | None:
        """The declared name closest to `name`; for the last part of a dotted name (an old
        un-namespaced name: gravity for pybullet.gravity), that dotted name."""
        moved = [n for n in self.names if "." in n and n.rpartition(".")[2] == name]
        return moved[0] if moved else nearest(name, self.names)

    def unknown(self, name: str) -> ParameterError:
        near = self.nearest(name)
        return ParameterError(f"unknown parameter {name!r}: {self.node} declares no such name"
                              + (f" (nearest declared name: {near!r})" if near else ""), name)

    def defaults(self) -> dict[str, Any]:
        return {s.name: s.default for s in self}

    def validate(self, given: Mapping[str, Any]):
        """The typed values of `given` (full names) over the defaults: unknown names, bad
        values and broken rules raise one ParameterError listing every problem."""
        problems: list[ParameterError] = [self.unknown(n) for n in given if n not in self.specs]
        merged = self.defaults()
        for name, value in given.items():
            if name in self.specs:
                try:
                    merged[name] = validate_value(self.specs[name], value)
                except ParameterError as exc:
                    problems.append(exc)
        if not problems:
            problems += self.broken_rules(merged)
        if problems:
            raise ParameterError("; ".join(map(str, problems)), problems[0].name, problems[0].value)
        return self.values(merged)

    def broken_rules(self, merged: Mapping[str, Any], changed: Iterable[str] | None = None) -> list[ParameterError]:
        out = []
        for check in self.checks:
            if changed is None or any(n in changed for n in check.names):
                try:
                    check.run(merged)
                except ParameterError as exc:
                    out.append(exc)
        return out

    def build(self, cls, values, **changes):
        """An instance of a core dataclass from the values of the parameters that fill its
        fields (spec.field, else the same name); arrays stay tuples; `changes` override."""
        d = as_dict(values)
        by_field = {(s.field or s.name): s.name for s in self}
        kwargs = {f.name: d[by_field[f.name]] for f in dataclasses.fields(cls) if f.name in by_field}
        kwargs.update(changes)
        return cls(**kwargs)

    def values(self, merged: Mapping[str, Any]):
        """The frozen values object of already validated values: values.gain,
        values.pybullet.gravity for a dotted name."""
        return _build(self.values_type, merged, "")


def _values_type(node: str, specs: list[ParamSpec], prefix: str = ""):
    """A frozen dataclass with one field per parameter (a nested one per dotted namespace)."""
    fields, seen = [], set()
    for spec in specs:
        rest = spec.name[len(prefix):]
        head, dot, _ = rest.partition(".")
        if head in seen:
            continue
        if dot:
            seen.add(head)
            sub = [s for s in specs if s.name[len(prefix):].startswith(head + ".")]
            fields.append((head, _values_type(node, sub, prefix + head + "."), None))
        else:
            seen.add(head)
            py = tuple if spec.is_array else SCALARS[spec.type]
            fields.append((head, py, None))
    title = "".join(w.capitalize() for w in (node + "_" + prefix).replace(".", "_").split("_"))
    cls = dataclasses.make_dataclass(title + "Parameters", [(n, t) for n, t, _ in fields], frozen=True)
    cls._lvs_prefix = prefix
    return cls


def _build(cls, merged, prefix):
    kwargs = {}
    for f in dataclasses.fields(cls):
        if dataclasses.is_dataclass(f.type):
            kwargs[f.name] = _build(f.type, merged, prefix + f.name + ".")
        else:
            kwargs[f.name] = merged[prefix + f.name]
    return cls(**kwargs)


def as_dict(values, prefix: str = "") -> dict[str, Any]:
    """{full name: value} of a values object."""
    out = {}
    for f in dataclasses.fields(values):
        v = getattr(values, f.name)
        if dataclasses.is_dataclass(v):
            out.update(as_dict(v, prefix + f.name + "."))
        else:
            out[prefix + f.name] = v
    return out


# ---------- core dataclasses: one source of defaults ----------
def specs_from_dataclass(cls, **fields: dict) -> list[ParamSpec]:
    """ParamSpecs of a core dataclass's fields, in field order, each default taken from the
    dataclass (so the value is written once, in the core, which has no rclpy). `fields` gives
    per field the rest of the spec (description, unit, range, ...; `name` when the parameter
    is named otherwise than the field); a field's metadata may carry `unit` and
    `description` too; Schema.build(cls, values) makes the dataclass back. Every field needs an
    entry: a new field of the core dataclass then fails loudly here instead of silently not
    being a parameter."""
    out = []
    names = [f.name for f in dataclasses.fields(cls)]
    extra = set(fields) - set(names)
    if extra:
        raise ValueError(f"{cls.__name__} has no fields {sorted(extra)}")
    for f in dataclasses.fields(cls):
        if f.name not in fields:
            raise ValueError(f"{cls.__name__}.{f.name} has no parameter spec")
        if f.default is not dataclasses.MISSING:
            default = f.default
        elif f.default_factory is not dataclasses.MISSING:
            default = f.default_factory()
        else:
            raise ValueError(f"{cls.__name__}.{f.name} has no default")
        kw = {k: v for k, v in f.metadata.items() if k in ("unit", "description")}
        kw.update(fields[f.name])
        if "type" not in kw:
            kw["type"] = _type_of(default, f"{cls.__name__}.{f.name}")
        if kw["type"].endswith("_array") and "length" not in kw and "element_ranges" not in kw:
            kw["length"] = len(default)
        out.append(ParamSpec(name=kw.pop("name", f.name), default=default, field=f.name, **kw))
    return out


def _type_of(default, where: str) -> str:
    for name, py in (("bool", bool), ("int", int), ("double", float), ("string", str)):
        if isinstance(default, py):
            return name
    if isinstance(default, (list, tuple)) and default:
        return _type_of(default[0], where) + "_array"
    raise ValueError(f"{where}: cannot infer a parameter type from {default!r}")


# ---------- rclpy ----------
def descriptor(spec: ParamSpec):
    """The ParameterDescriptor of a spec: description with the unit, the range rclpy enforces
    for scalars, the constraints in words (per-element ranges, choices, length, which rclpy
    does not check: the on-set callback does), read_only unless dynamic."""
    from rcl_interfaces.msg import ParameterDescriptor, ParameterType
    d = ParameterDescriptor(
        description=spec.ros_description(),
        type=getattr(ParameterType, "PARAMETER_" + spec.type.upper().replace("INT", "INTEGER")),
        additional_constraints=spec.constraints(),
        read_only=spec.read_only)
    if spec.range is not None and not spec.is_array:
        if spec.type == "int":
            d.integer_range = [spec.range.ros_range(integer=True)]
        else:
            d.floating_point_range = [spec.range.ros_range(integer=False)]
    return d


def _ros_value(spec: ParamSpec, value):
    return list(value) if spec.is_array else value


# What every node that declares a schema passes to rclpy's Node: the overrides of
# --params-file and -p become parameters of the node, so that declare() reads them with the public
# list_parameters / get_parameter (rclpy has no public accessor for the overrides themselves).
# declare() then refuses a name the schema does not declare, and declares the others again
# with their descriptors; set_parameters of an undeclared name stays refused at run time.
NODE_OPTIONS = {"automatically_declare_parameters_from_overrides": True}


def parameter_overrides(node) -> dict[str, Any]:
    """{name: value} given to this node by --params-file and -p (and the Node constructor's
    parameter_overrides), read from the parameters rclpy declared from them: the node must be
    made with NODE_OPTIONS. rclpy's own parameters (BUILTIN) are left out."""
    names = node.list_parameters([], 0).names   # depth 0: every name, however nested
    return {n: node.get_parameter(n).value for n in names if n not in BUILTIN}


class BoundParameters:
    """A schema declared on a node: `values` is always the current typed values object."""

    def __init__(self, node, schema: Schema, on_change: Callable[[Any, set[str]], None] | None = None):
        self.node, self.schema, self.on_change = node, schema, on_change
        given = parameter_overrides(node)
        ours = {n: v for n, v in given.items() if n in schema}
        unknown = [n for n in given if n not in schema and not n.startswith(BUILTIN_PREFIXES)]
        problems = [schema.unknown(n) for n in unknown]
        try:
            self.values = schema.validate(ours)
        except ParameterError as exc:
            problems.append(exc)
        if problems:
            raise ParameterError("; ".join(map(str, problems)), problems[0].name, problems[0].value)
        current = as_dict(self.values)
        for name in ours:   # declared from the overrides without a descriptor (NODE_OPTIONS)
            node.undeclare_parameter(name)
        # With no override of ours seen, rclpy may still hold some: a node made without
        # NODE_OPTIONS. Declared without ignore_override, such an override shows (or fails).
        unseen = []
        for spec in schema:
            try:
                got = node.declare_parameter(spec.name, _ros_value(spec, current[spec.name]),
                                             descriptor(spec), ignore_override=bool(ours)).value
            except Exception:  # rclpy's type or range exception for the override
                got = None
            want = current[spec.name]
            if not ours and (got is None or (list(got) != list(want) if spec.is_array else got != want)):
                unseen.append(spec.name)
        if unseen:
            raise ParameterError(f"{schema.node}: overrides of {', '.join(unseen)} were not read: make the node "
                                 "with Node(name, **lvs_ros.ros.parameters.NODE_OPTIONS)", unseen[0])
        node.add_pre_set_parameters_callback(self._pre_set)
        node.add_on_set_parameters_callback(self._on_set)
        node.add_post_set_parameters_callback(self._post_set)

    def _pre_set(self, params):
        """Run time: an integer for a double parameter is taken as the double (as at start-up).
        A name the node does not declare (an old un-namespaced one: target_xyz for
        pybullet.target_xyz) is logged with the nearest declared name: rclpy refuses it next,
        before any callback, with a reason that does not say which (rclpy 7.1.6 lists the
        undeclared names after consuming the first: "Invalid access to undeclared
        parameter(s): []")."""
        from rclpy.parameter import Parameter
        out = []
        for p in params:
            spec = self.schema.specs.get(p.name)
            if spec is None and not self.node.has_parameter(p.name):
                self.node.get_logger().warning(f"set_parameters refused: {self.schema.unknown(p.name)}")
            if spec is not None and spec.scalar_type == "double" and p.type_ in (
                    Parameter.Type.INTEGER, Parameter.Type.INTEGER_ARRAY):
                p = Parameter(p.name, value=_ros_value(spec, coerce(spec, p.value)))
            out.append(p)
        return out

    def candidate(self, params) -> tuple[dict[str, Any], set[str]]:
        """The values the node would have after `params`, validated; ParameterError if not."""
        merged = as_dict(self.values)
        changed = set()
        for p in params:
            spec = self.schema.specs.get(p.name)
            if spec is None:
                continue           # rclpy's own (use_sim_time) or the node's other parameters
            if not spec.dynamic:
                raise ParameterError(f"parameter {p.name} is read at start only (not dynamic)", p.name)
            merged[p.name] = validate_value(spec, p.value)
            changed.add(p.name)
        problems = self.schema.broken_rules(merged, changed)
        if problems:
            raise ParameterError("; ".join(map(str, problems)), problems[0].name)
        return merged, changed

    def _on_set(self, params):
        from rcl_interfaces.msg import SetParametersResult
        try:
            self.candidate(params)
        except ParameterError as exc:
            return SetParametersResult(successful=False, reason=str(exc))
        return SetParametersResult(successful=True)

    def _post_set(self, params) -> None:
        merged, changed = self.candidate(params)
        if not changed:
            return
        self.values = self.schema.values(merged)
        if self.on_change is not None:
            self.on_change(self.values, changed)


def declare(node, schema: Schema, on_change: Callable[[Any, set[str]], None] | None = None) -> BoundParameters:
    """Declare the schema on the node (call it first in the constructor, after
    super().__init__(name, **NODE_OPTIONS)) and return the BoundParameters; `.values` holds the start-up values.
    Raises ParameterError (a ValueError: common.run prints it as one line and exits 1) for an
    unknown name, a bad value or a broken rule. on_change(values, changed_names) runs after a
    run-time change of dynamic parameters was validated and set. Call it before adding other
    on-set callbacks (rclpy runs those on each declaration too), and add no other pre-set
    callback (rclpy concatenates the lists the pre-set callbacks return)."""
    return BoundParameters(node, schema, on_change)


# ---------- config files ----------
def check_yaml(path, schema: Schema, text: str | None = None, comments: bool = True) -> list[str]:
    """Problems of a parameter file `<node>: ros__parameters: {...}` for this schema, each
    "<file>:<line>: <what>": a name the node does not declare (with the nearest), a value
    the node would refuse at start-up (including mixed int/float lists, which rcl refuses),
    a key without a comment documenting it. A key is documented by the comment lines right
    above it, or, in a run of keys with no blank line under one comment, by that comment
    when it names the key (a name with `_`) or when the key differs from the run's first key
    in one `_` word of a pair (low/high, lower/upper, left/right, min/max: tip_hsv_low /
    tip_hsv_high, left_device / right_device). comments=False: names and values only."""
    import yaml
    path = pathlib.Path(path)
    text = path.read_text() if text is None else text
    lines = text.splitlines()
    where = path.name
    try:
        root = yaml.compose(text, Loader=yaml.SafeLoader)
    except yaml.YAMLError as exc:
        return [f"{where}: not YAML: {exc}".replace("\n", " ")]
    if not isinstance(root, yaml.MappingNode):
        return [f"{where}: not a mapping of node names"]
    problems = []
    params_node = None
    for k, v in root.value:
        if k.value in (schema.node, "/" + schema.node):
            params_node = v
        elif k.value != "/**":
            problems.append(f"{where}:{k.start_mark.line + 1}: {k.value!r} is not the node {schema.node!r}")
    if params_node is None:
        return problems + [f"{where}: no {schema.node}: ros__parameters: section"]
    inner = dict((k.value, (k, v)) for k, v in params_node.value) if isinstance(params_node, yaml.MappingNode) else {}
    if "ros__parameters" not in inner:
        return problems + [f"{where}:{params_node.start_mark.line + 1}: {schema.node} has no ros__parameters"]
    found: dict[str, Any] = {}
    params = inner["ros__parameters"][1]
    if not isinstance(params, yaml.MappingNode):
        return problems + [f"{where}:{params.start_mark.line + 1}: ros__parameters is not a mapping"]
    for name, k, v, siblings, i in _leaves(params):
        line = k.start_mark.line + 1
        if comments and not _documented(lines, siblings, i):
            problems.append(f"{where}:{line}: {name} has no comment above it")
        value = yaml.safe_load(yaml.serialize(v))
        if isinstance(value, list) and {type(x) for x in value} == {int, float}:
            problems.append(f"{where}:{line}: {name} = {value!r} mixes integers and floats "
                            "(rcl refuses the file: write 1.0, not 1)")
            continue
        if name in BUILTIN:
            if not isinstance(value, bool):
                problems.append(f"{where}:{line}: {name} = {value!r} is not a bool")
            continue
        if name not in schema:
            problems.append(f"{where}:{line}: {schema.unknown(name)}")
            continue
        try:
            found[name] = validate_value(schema[name], value)
        except ParameterError as exc:
            problems.append(f"{where}:{line}: {exc}")
    merged = {**schema.defaults(), **found}
    problems += [f"{where}: {p}" for p in schema.broken_rules(merged, set(found))]
    return problems


def _leaves(mapping, prefix: str = ""):
    """(dotted name, key node, value node, sibling pairs, index) of every leaf of a YAML
    mapping node, nested mappings read as namespaces (pybullet: {clock: ...}: pybullet.clock)."""
    import yaml
    for i, (k, v) in enumerate(mapping.value):
        name = prefix + str(k.value)
        if isinstance(v, yaml.MappingNode):
            yield from _leaves(v, name + ".")
        else:
            yield name, k, v, mapping.value, i


# The comment at the end of a key's line in config/*.yaml that states the schema's type, unit,
# range and whether the parameter may change at run time, generated from the schema
# (with_schema_lines; `python -m lvs_ros.ros.config_comments` rewrites the files).
SCHEMA_MARK = "#:"
REWRITE_COMMAND = "python -m lvs_ros.ros.config_comments"


def schema_line(spec: ParamSpec) -> str:
    """What the schema says of a parameter, for its line in a config file:
    "double, > 0 [1/s], finite; dynamic"."""
    constraints = spec.constraints()
    unit = f" [{spec.unit}]" if spec.unit and f"[{spec.unit}]" not in constraints else ""
    text = spec.type + unit + (f", {constraints}" if constraints else "")
    return text + ("; dynamic" if spec.dynamic else "; read at start")


def with_schema_lines(text: str, schema: Schema) -> str:
    """The parameter file `text` with every declared key's value followed by
    `  #: <schema_line>` (replacing an older one). Keys the schema does not declare are left
    as they are (check_yaml reports them). ValueError for another comment after a value:
    comments go above the key."""
    import yaml
    root = yaml.compose(text, Loader=yaml.SafeLoader)
    params = None
    if isinstance(root, yaml.MappingNode):
        for k, v in root.value:
            if k.value in (schema.node, "/" + schema.node) and isinstance(v, yaml.MappingNode):
                params = next((pv for pk, pv in v.value if pk.value == "ros__parameters"), None)
    if not isinstance(params, yaml.MappingNode):
        return text
    lines = text.split("\n")
    for name, _, v, _, _ in _leaves(params):
        if name not in schema:
            continue
        n, col = v.end_mark.line, v.end_mark.column
        rest = lines[n][col:].strip()
        if rest and not rest.startswith(SCHEMA_MARK):
            raise ValueError(f"{schema.node}: line {n + 1}: a comment after the value of {name}: "
                             "put it on the line above the key")
        lines[n] = lines[n][:col].rstrip() + f"  {SCHEMA_MARK} {schema_line(schema[name])}"
    return "\n".join(lines)


def stale_schema_lines(path, schema: Schema) -> list[str]:
    """Problems "<file>:<line>: ..." where a config file's `#:` lines do not say what the
    schema says (a new or changed parameter), each with the command that rewrites them."""
    path = pathlib.Path(path)
    old = path.read_text().split("\n")
    new = with_schema_lines("\n".join(old), schema).split("\n")
    return [f"{path.name}:{i + 1}: the schema says `{b.partition(SCHEMA_MARK)[2].strip()}`: "
            f"run `{REWRITE_COMMAND}` to write it (from lvs_ros/ros/schemas.py)"
            for i, (a, b) in enumerate(zip(old, new)) if a != b]


# words that make two parameters one documented pair (tip_hsv_low / tip_hsv_high)
PAIR_WORDS = [{"low", "high"}, {"lower", "upper"}, {"left", "right"}, {"min", "max"}]


def _is_comment(line: str) -> bool:
    return line.strip().startswith("#")


def _comment_above(lines: Sequence[str], line: int) -> list[str]:
    """The full-line comments directly above 0-based line `line`, top first."""
    out, i = [], line - 1
    while i >= 0 and _is_comment(lines[i]):
        out.insert(0, lines[i].strip().lstrip("#"))
        i -= 1
    return out


def _documented(lines: Sequence[str], pairs, i: int) -> bool:
    key = str(pairs[i][0].value)
    if _comment_above(lines, pairs[i][0].start_mark.line):
        return True
    # walk up the run of sibling keys with nothing but their own lines between them
    j = i
    while j > 0:
        above = pairs[j][0].start_mark.line - 1
        if above < 0 or not lines[above].strip() or _is_comment(lines[above]):
            return False
        j -= 1
        comment = _comment_above(lines, pairs[j][0].start_mark.line)
        if comment:
            first = str(pairs[j][0].value)
            words = " ".join(comment).replace("`", " ")
            named = "_" in key and re.search(rf"(?<![\w.]){re.escape(key)}(?![\w])", words)
            a, b = key.split("_"), first.split("_")
            differ = [{x, y} for x, y in zip(a, b) if x != y]
            pair = len(a) == len(b) > 1 and len(differ) == 1 and differ[0] in PAIR_WORDS
            return bool(named or pair)
    return False
