"""lvs_ros.ros.parameters: schemas -> descriptors, start-up and run-time validation, unknown
names, the YAML checker and the values object, on in-process rclpy nodes (no node process)."""
import dataclasses
import math
import textwrap

import pytest

from lvs_ros.core.control import ServoParams
from lvs_ros.ros import parameters as P
from lvs_ros.ros.schemas import BLOB_TRACKER, HOAP1_BRIDGE, LVS_CONTROLLER, SCHEMAS, STEREO_CAMERA


@pytest.fixture(scope="module")
def context():
    import rclpy
    from rclpy.context import Context
    ctx = Context()
    rclpy.init(context=ctx)
    yield ctx
    rclpy.shutdown(context=ctx)


@pytest.fixture
def make_node(context, tmp_path):
    """make_node(schema, '-p', 'gain:=1.0', params={...}) -> (node, bound): a node named as
    the schema's, with these overrides (params: written to a --params-file), schema declared."""
    from rclpy.node import Node
    import yaml
    nodes = []

    def make(schema, *args, params=None, on_change=None):
        cli = ["--ros-args"]
        if params is not None:   # before the -p arguments, as conftest's NodeProcess does
            path = tmp_path / f"{schema.node}_{len(nodes)}.yaml"
            path.write_text(yaml.safe_dump({schema.node: {"ros__parameters": params}}))
            cli += ["--params-file", str(path)]
        cli += list(args)
        node = Node(schema.node, context=context, cli_args=cli, start_parameter_services=False,
                    **P.NODE_OPTIONS)
        nodes.append(node)
        return node, P.declare(node, schema, on_change=on_change)

    yield make
    for node in nodes:
        node.destroy_node()


def test_a_node_made_without_node_options_refuses_the_overrides_it_cannot_read(context):
    """Without NODE_OPTIONS rclpy keeps -p and --params-file to itself: declare() must not
    start with the defaults as if nothing had been given."""
    from rclpy.node import Node
    for value in ("2.0", "2"):     # a double, and an int rclpy refuses for a double parameter
        node = Node(LVS_CONTROLLER.node, context=context, start_parameter_services=False,
                    cli_args=["--ros-args", "-p", f"gain:={value}"])
        try:
            with pytest.raises(P.ParameterError, match="overrides of gain were not read: make the node with "
                               r"Node\(name, \*\*lvs_ros.ros.parameters.NODE_OPTIONS\)"):
                P.declare(node, LVS_CONTROLLER)
        finally:
            node.destroy_node()
    node = Node(LVS_CONTROLLER.node, context=context, start_parameter_services=False)
    try:
        assert P.declare(node, LVS_CONTROLLER).values.gain == 4.0    # nothing given: the defaults
    finally:
        node.destroy_node()


def startup_error(make_node, schema, *args, params=None) -> str:
    with pytest.raises(P.ParameterError) as info:
        make_node(schema, *args, params=params)
    message = str(info.value)
    assert "\n" not in message
    return message


def set_param(node, name, value):
    from rclpy.parameter import Parameter
    return node.set_parameters([Parameter(name, value=value)])[0]


# ---------- specs and descriptors ----------
def test_descriptors_carry_type_range_unit_and_read_only(context):
    from rcl_interfaces.msg import ParameterType
    gain = P.descriptor(LVS_CONTROLLER["gain"])
    assert gain.type == ParameterType.PARAMETER_DOUBLE and gain.read_only
    assert gain.description.endswith("[1/s]") and "> 0" in gain.additional_constraints
    (r,) = gain.floating_point_range
    assert (r.from_value, r.to_value, r.step) == (0.0, math.inf, 0.0)
    width = P.descriptor(STEREO_CAMERA["width"])
    assert width.type == ParameterType.PARAMETER_INTEGER and not width.floating_point_range
    (r,) = width.integer_range
    assert (r.from_value, r.to_value, r.step) == (1, 2 ** 63 - 1, 1)
    fov = P.descriptor(STEREO_CAMERA["vertical_fov"]).floating_point_range[0]
    assert (fov.from_value, fov.to_value) == (0.0, math.pi)
    target = P.descriptor(STEREO_CAMERA["pybullet.target_xyz"])
    assert target.type == ParameterType.PARAMETER_DOUBLE_ARRAY and not target.read_only
    assert "3 elements" in target.additional_constraints and target.description.endswith("[m]")
    hsv = P.descriptor(BLOB_TRACKER["tip_hsv_low"])
    assert hsv.type == ParameterType.PARAMETER_INTEGER_ARRAY
    assert "[0, 179], [0, 255], [0, 255]" in hsv.additional_constraints
    backend = P.descriptor(HOAP1_BRIDGE["backend"])
    assert "'pybullet', 'ros2_control'" in backend.additional_constraints


def test_the_hsv_parameters_take_their_bounds_from_the_tracker():
    """One statement of OpenCV's HSV bounds (core.tracking.HSV_LIMITS): at each element's
    edges the schema accepts exactly what HsvRange accepts."""
    from lvs_ros.core.tracking import HSV_LIMITS, HsvRange
    names = [spec.name for spec in BLOB_TRACKER if "_hsv_" in spec.name]
    assert len(names) == 4
    for name in names:
        spec = BLOB_TRACKER[name]
        assert [(r.min, r.max) for r in spec.element_ranges] == list(HSV_LIMITS)
        for i, (lo, hi) in enumerate(HSV_LIMITS):
            for x in (lo - 1, lo, hi, hi + 1):
                value = [lo2 for lo2, _ in HSV_LIMITS]
                value[i] = x
                try:
                    P.validate_value(spec, value)
                    schema_ok = True
                except P.ParameterError:
                    schema_ok = False
                try:
                    HsvRange(tuple(value), tuple(h for _, h in HSV_LIMITS))
                    core_ok = True
                except ValueError:
                    core_ok = False
                assert schema_ok == core_ok == (lo <= x <= hi), (name, value)


@pytest.mark.parametrize("schema", SCHEMAS.values(), ids=list(SCHEMAS))
def test_every_schema_declares_on_a_node_with_its_defaults(make_node, schema):
    node, bound = make_node(schema)
    for spec in schema:
        value = node.get_parameter(spec.name).value
        assert (tuple(value) if spec.is_array else value) == spec.default
        assert node.describe_parameter(spec.name).read_only == (not spec.dynamic)
    assert P.as_dict(bound.values) == schema.defaults()


def test_a_spec_whose_default_breaks_its_own_range_fails_at_definition():
    with pytest.raises(P.ParameterError, match="gain = 0.0 is out of range"):
        P.ParamSpec("gain", "double", 0.0, "lambda", unit="1/s", range=P.Range.gt(0))
    with pytest.raises(ValueError, match="type"):
        P.ParamSpec("gain", "float", 1.0, "lambda")
    with pytest.raises(ValueError, match="twice"):
        P.Schema("n", [P.ParamSpec("a", "int", 1, "a"), P.ParamSpec("a", "int", 2, "a")])


def test_range_bounds_and_steps():
    assert not P.Range.gt(0).contains(0) and P.Range.ge(0).contains(0)
    assert P.Range.open(0, math.pi).contains(1.0) and not P.Range.open(0, math.pi).contains(math.pi)
    assert P.Range.closed(0, 10, step=2).contains(4) and not P.Range.closed(0, 10, step=2).contains(3)
    assert str(P.Range.open(0, math.pi)) == "(0, 3.14159)" and str(P.Range.ge(1)) == ">= 1"


# ---------- start-up ----------
@pytest.mark.parametrize("schema, name, value, allowed", [
    (LVS_CONTROLLER, "gain", -4.0, "> 0 [1/s]"),
    (LVS_CONTROLLER, "gain", 0.0, "> 0 [1/s]"),
    (LVS_CONTROLLER, "stale_frames", -1.0, ">= 1 [camera periods]"),
    (LVS_CONTROLLER, "stale_frames", 0.5, ">= 1 [camera periods]"),
    (LVS_CONTROLLER, "converge_threshold", -1.0, "> 0 [rad]"),
    (LVS_CONTROLLER, "max_velocity", [1.0, 0.0, 1.0], "element 1 (0.0) is out of range: must be > 0 [rad/s]"),
    (LVS_CONTROLLER, "max_velocity", [-1.0, -1.0, -1.0], "element 0 (-1.0) is out of range"),
    (BLOB_TRACKER, "max_unmatched", -1, ">= 1"),
    (BLOB_TRACKER, "max_unmatched", 0, ">= 1"),
    (HOAP1_BRIDGE, "publish_rate_hz", -5.0, "> 0 [Hz]"),
    (STEREO_CAMERA, "vertical_fov", math.pi, "in (0, 3.14159) [rad]"),
    (STEREO_CAMERA, "width", 0, ">= 1 [px]"),
])
def test_out_of_range_is_refused_at_startup_naming_parameter_value_and_range(make_node, schema, name, value, allowed):
    message = startup_error(make_node, schema, params={name: value})   # through --params-file
    assert f"parameter {name} = {value!r}" in message and allowed in message


def test_p_after_the_params_file_wins_and_is_validated(make_node):
    message = startup_error(make_node, LVS_CONTROLLER, "-p", "gain:=-4.0", params={"gain": 2.0})
    assert "gain = -4.0 is out of range: must be > 0" in message
    _, bound = make_node(LVS_CONTROLLER, "-p", "gain:=1.5", params={"gain": 2.0})
    assert bound.values.gain == 1.5


def test_wrong_types_lengths_choices_and_non_finite_are_refused_at_startup(make_node):
    assert "is not one of 'pybullet', 'opencv' (nearest: 'pybullet')" in \
        startup_error(make_node, STEREO_CAMERA, "-p", "backend:=pybulet")
    assert "has 2 elements, needs 3" in startup_error(make_node, STEREO_CAMERA,
                                                      params={"pybullet": {"target_xyz": [1.0, 2.0]}})
    assert "width = 320.5 is not an integer" in startup_error(make_node, STEREO_CAMERA, "-p", "width:=320.5")
    assert "gain = nan is not finite" in startup_error(make_node, LVS_CONTROLLER, "-p", "gain:=.nan")
    assert "is not one of 'ring', 'blob'" in startup_error(make_node, BLOB_TRACKER, params={"target_model": "disc"})
    # a rule over two parameters: s and v need low <= high
    message = startup_error(make_node, BLOB_TRACKER, params={"tip_hsv_low": [20, 200, 100],
                                                             "tip_hsv_high": [35, 100, 255]})
    assert "tip_hsv_low = [20, 200, 100], tip_hsv_high = [35, 100, 255]" in message and "low <= high" in message
    # every problem in the one line
    message = startup_error(make_node, LVS_CONTROLLER, "-p", "gain:=-4.0", "-p", "stale_frames:=-1.0")
    assert "gain = -4.0" in message and "stale_frames = -1.0" in message
    # the adaptive gain must not grow with the error (it would turn negative)
    message = startup_error(make_node, LVS_CONTROLLER, params={"gain_at_zero": 1.0, "gain_at_infinity": 2.0})
    assert "gain_at_zero = 1.0, gain_at_infinity = 2.0" in message and "gain_at_zero >= gain_at_infinity" in message


def test_integers_for_doubles_and_for_device_strings_are_taken(make_node):
    _, bound = make_node(LVS_CONTROLLER, "-p", "gain:=3", "-p", "max_velocity:=[2,2,2]")
    assert bound.values.gain == 3.0 and isinstance(bound.values.gain, float)
    assert bound.values.max_velocity == (2.0, 2.0, 2.0)
    node, bound = make_node(STEREO_CAMERA, "-p", "opencv.left_device:=0", params={"opencv": {"right_device": 2}})
    assert (bound.values.opencv.left_device, bound.values.opencv.right_device) == ("0", "2")
    assert node.get_parameter("opencv.right_device").value == "2"
    # a bool is not an integer, an integer is not a string elsewhere
    assert "is not a number" in startup_error(make_node, LVS_CONTROLLER, "-p", "gain:=true")
    assert "robot = 3 is not a string" in startup_error(make_node, LVS_CONTROLLER, "-p", "robot:=3")


# ---------- unknown names ----------
def test_unknown_name_is_a_startup_error_naming_the_nearest(make_node):
    message = startup_error(make_node, LVS_CONTROLLER, params={"gian": 3.0})
    assert "unknown parameter 'gian'" in message and "nearest declared name: 'gain'" in message
    message = startup_error(make_node, BLOB_TRACKER, "-p", "max_unmached:=3")
    assert "'max_unmached'" in message and "'max_unmatched'" in message
    message = startup_error(make_node, HOAP1_BRIDGE, "-p", "pybulet.gravity:=1.0")
    assert "unknown parameter 'pybulet.gravity'" in message and "'pybullet.gravity'" in message


@pytest.mark.parametrize("schema, old, new", [
    (STEREO_CAMERA, "trigger", "pybullet.trigger"), (STEREO_CAMERA, "target_xyz", "pybullet.target_xyz"),
    (STEREO_CAMERA, "loop_video", "opencv.loop_video"), (HOAP1_BRIDGE, "gravity", "pybullet.gravity"),
    (HOAP1_BRIDGE, "clock", "pybullet.clock"), (HOAP1_BRIDGE, "controller", "ros2_control.controller"),
])
def test_an_old_un_namespaced_name_is_unknown_and_names_the_new_one(make_node, schema, old, new):
    """At start-up (a parameter file or -p of before the namespaces) and at run time."""
    assert old not in schema and new in schema
    message = startup_error(make_node, schema, params={old: schema[new].default})
    assert f"unknown parameter {old!r}" in message and f"nearest declared name: {new!r}" in message
    from rclpy.exceptions import ParameterNotDeclaredException
    node, _ = make_node(schema)
    with pytest.raises(ParameterNotDeclaredException, match="undeclared"):
        set_param(node, old, schema[new].default)


def test_nested_and_dotted_names_reach_the_node_alike(make_node):
    """A parameter file nests a namespace (pybullet: {clock: ...}), -p dots it; -p wins."""
    _, bound = make_node(HOAP1_BRIDGE, "-p", "pybullet.frame_rate_hz:=15.0",
                         params={"pybullet": {"clock": "realtime", "frame_rate_hz": 60.0},
                                 "ros2_control": {"controller": "c"}, "publish_rate_hz": 50.0})
    assert (bound.values.pybullet.clock, bound.values.pybullet.frame_rate_hz) == ("realtime", 15.0)
    assert bound.values.ros2_control.controller == "c" and bound.values.publish_rate_hz == 50.0


def test_rclpy_own_parameters_are_not_unknown(make_node):
    node, _ = make_node(LVS_CONTROLLER, "-p", "use_sim_time:=true")
    assert node.get_parameter("use_sim_time").value is True


def test_nearest_finds_misspelt_transposed_and_old_names():
    assert P.nearest("gian", LVS_CONTROLLER.names) == "gain"
    assert P.nearest("GAIN", LVS_CONTROLLER.names) == "gain"
    assert P.nearest("stale_frams", LVS_CONTROLLER.names) == "stale_frames"
    assert P.nearest("stale_timeout", LVS_CONTROLLER.names) == "stale_frames"   # the old name
    assert P.nearest("x", []) is None


# ---------- run time ----------
def test_out_of_range_set_parameters_is_refused_by_rclpy_itself(make_node):
    node, bound = make_node(BLOB_TRACKER)
    result = set_param(node, "min_area", -1.0)
    # rclpy's own FloatingPointRange check (its wording), before any callback of ours
    assert not result.successful and result.reason.startswith("Parameter min_area out of range")
    assert node.get_parameter("min_area").value == BLOB_TRACKER["min_area"].default
    assert bound.values.min_area == BLOB_TRACKER["min_area"].default


def test_run_time_changes_are_validated_and_applied(make_node):
    seen = []
    node, bound = make_node(BLOB_TRACKER, on_change=lambda values, changed: seen.append((values, changed)))
    for name, value, why in [
            ("tip_hsv_low", [200, 150, 100], "element 0 (200) is out of range: must be in [0, 179]"),
            ("tip_hsv_low", [20, 150], "has 2 elements, needs 3"),
            ("tip_hsv_high", [35, 100, 255], "low <= high"),            # s low 150 > s high 100
            ("max_unmatched", 3, "read-only")]:                          # not dynamic
        result = set_param(node, name, value)
        assert not result.successful and why in result.reason, result.reason
    assert seen == [] and bound.values == BLOB_TRACKER.validate({})
    assert set_param(node, "min_area", 50).successful                    # an integer: 50.0
    values, changed = seen[-1]
    assert changed == {"min_area"} and values.min_area == 50.0 and bound.values is values
    assert node.get_parameter("min_area").value == 50.0
    assert set_param(node, "tip_hsv_low", [22, 160, 110]).successful
    assert bound.values.tip_hsv_low == (22, 160, 110) and bound.values.min_area == 50.0


def test_run_time_refuses_non_finite_and_wrong_length_arrays(make_node):
    node, bound = make_node(STEREO_CAMERA)
    assert not set_param(node, "pybullet.target_xyz", [math.nan, 0.0, 0.0]).successful
    assert not set_param(node, "pybullet.target_xyz", [math.inf, 0.0, 0.0]).successful
    assert not set_param(node, "pybullet.target_xyz", [0.1, 0.2]).successful
    assert not set_param(node, "width", 64).successful
    assert set_param(node, "pybullet.target_xyz", [0.1, 0.2, 0.3]).successful
    assert bound.values.pybullet.target_xyz == (0.1, 0.2, 0.3)


def test_non_dynamic_is_refused_at_run_time_even_without_read_only(make_node):
    """The on-set callback refuses it too, should a descriptor be changed to writable."""
    from rclpy.parameter import Parameter
    _, bound = make_node(LVS_CONTROLLER)
    with pytest.raises(P.ParameterError, match="gain is read at start only"):
        bound.candidate([Parameter("gain", value=2.0)])


# ---------- values object and core dataclasses ----------
def test_values_are_frozen_and_typed():
    values = LVS_CONTROLLER.validate({"gain": 2.0})
    assert values.gain == 2.0 and values.max_velocity == ServoParams().max_velocity
    with pytest.raises(dataclasses.FrozenInstanceError):
        values.gain = 3.0
    hints = {f.name: f.type for f in dataclasses.fields(values)}
    assert (hints["gain"], hints["max_velocity"], hints["robot"], hints["start_paused"]) == (float, tuple, str, bool)


def test_dotted_names_are_nested_namespaces():
    schema = P.Schema("n", [P.ParamSpec("pybullet.gravity", "double", 0.0, "g", unit="m/s^2"),
                            P.ParamSpec("pybullet.rate_hz", "double", 240.0, "r", range=P.Range.gt(0)),
                            P.ParamSpec("backend", "string", "pybullet", "b")])
    values = schema.validate({"pybullet.gravity": -9.81})
    assert values.pybullet.gravity == -9.81 and values.pybullet.rate_hz == 240.0
    assert P.as_dict(values) == {"pybullet.gravity": -9.81, "pybullet.rate_hz": 240.0, "backend": "pybullet"}


def test_servo_params_defaults_come_from_the_core_dataclass_once():
    core = ServoParams()
    specs = {s.field: s for s in LVS_CONTROLLER if s.field}
    assert sorted(specs) == sorted(f.name for f in dataclasses.fields(ServoParams))
    for f in dataclasses.fields(ServoParams):
        assert specs[f.name].default == getattr(core, f.name)
    assert specs["adaptive"].name == "adaptive_gain"          # a parameter named otherwise
    assert LVS_CONTROLLER["max_velocity"].length == len(core.max_velocity)
    assert LVS_CONTROLLER.build(ServoParams, LVS_CONTROLLER.validate({})) == core
    values = LVS_CONTROLLER.validate({"gain": 2.5, "adaptive_gain": True})
    assert LVS_CONTROLLER.build(ServoParams, values) == dataclasses.replace(core, gain=2.5, adaptive=True)


def test_specs_from_dataclass_needs_every_field_and_reads_metadata():
    @dataclasses.dataclass
    class Toy:
        rate: float = dataclasses.field(default=10.0, metadata={"unit": "Hz"})
        names: tuple = ("a", "b")
    specs = P.specs_from_dataclass(Toy, rate=dict(description="r", range=P.Range.gt(0)),
                                   names=dict(description="n"))
    assert [(s.name, s.type, s.unit, s.length) for s in specs] == [
        ("rate", "double", "Hz", None), ("names", "string_array", "", 2)]
    with pytest.raises(ValueError, match="Toy.names has no parameter spec"):
        P.specs_from_dataclass(Toy, rate=dict(description="r"))
    with pytest.raises(ValueError, match="no fields"):
        P.specs_from_dataclass(Toy, rate=dict(description="r"), names=dict(description="n"), gian={})


# ---------- YAML checker ----------
def yaml_problems(tmp_path, schema, body: str) -> list[str]:
    path = tmp_path / "x.yaml"
    path.write_text(textwrap.dedent(body))
    return P.check_yaml(path, schema)


def test_yaml_checker_passes_a_documented_valid_file(tmp_path):
    assert yaml_problems(tmp_path, LVS_CONTROLLER, """\
        lvs_controller:
          ros__parameters:
            # lambda [1/s]
            gain: 4.0
            # CONVERGED once |V - V_d| stays below this for converge_hold [s]
            converge_threshold: 0.003
            converge_hold: 0.3
            # velocity limits [rad/s]
            max_velocity: [1.0,
                           1.0, 1.0]
        """) == []


def test_schema_lines_state_type_unit_range_and_are_rewritten_not_added_twice(tmp_path):
    body = textwrap.dedent("""\
        lvs_controller:
          ros__parameters:
            # lambda
            gain: 4.0
            # velocity limits
            max_velocity: [1.0, 1.0, 1.0]  #: an old line
            # not a parameter of the node: left alone for check_yaml
            gian: 1.0
        """)
    text = P.with_schema_lines(body, LVS_CONTROLLER)
    assert "    gain: 4.0  #: double, > 0 [1/s], finite; read at start\n" in text
    assert "max_velocity: [1.0, 1.0, 1.0]  #: double_array, 3 elements, each > 0 [rad/s], each finite;" in text
    assert "an old line" not in text and "gian: 1.0\n" in text
    assert P.with_schema_lines(text, LVS_CONTROLLER) == text
    path = tmp_path / "lvs_controller.yaml"
    path.write_text(body)
    stale = P.stale_schema_lines(path, LVS_CONTROLLER)
    assert [s.split(":")[1] for s in stale] == ["4", "6"]
    assert all(P.REWRITE_COMMAND in s for s in stale)
    path.write_text(text)
    assert P.stale_schema_lines(path, LVS_CONTROLLER) == []
    assert P.check_yaml(path, LVS_CONTROLLER) == [
        "lvs_controller.yaml:8: unknown parameter 'gian': lvs_controller declares no such name "
        "(nearest declared name: 'gain')"]
    with pytest.raises(ValueError, match="put it on the line above the key"):
        P.with_schema_lines(body.replace("gain: 4.0", "gain: 4.0  # lambda"), LVS_CONTROLLER)


def test_yaml_checker_reads_namespaces_as_nested_mappings_and_dotted_keys(tmp_path):
    assert yaml_problems(tmp_path, HOAP1_BRIDGE, """\
        hoap1_bridge:
          ros__parameters:
            # wall clock
            pybullet:
              # realtime | lockstep
              clock: realtime
            # the controller
            ros2_control.controller: c
        """) == []
    problems = yaml_problems(tmp_path, HOAP1_BRIDGE, """\
        hoap1_bridge:
          ros__parameters:
            # an old name
            gravity: 0.0
            pybullet:
              # not a choice
              clock: wall
              frame_rate_hz: 30.0
        """)
    assert problems == [
        "x.yaml:4: unknown parameter 'gravity': hoap1_bridge declares no such name (nearest declared name: "
        "'pybullet.gravity')",
        "x.yaml:7: parameter pybullet.clock = 'wall' is not one of 'lockstep', 'realtime' (nearest: 'realtime')",
        "x.yaml:8: pybullet.frame_rate_hz has no comment above it",
    ]


def test_yaml_checker_finds_unknown_key_bad_value_and_missing_comment(tmp_path):
    problems = yaml_problems(tmp_path, LVS_CONTROLLER, """\
        lvs_controller:
          ros__parameters:
            # lambda [1/s]
            gian: 4.0
            # limit [camera periods]
            stale_frames: -1.0

            j3_margin: 0.035
            # limits
            max_velocity: [1, 1.0, 1.0]
        """)
    assert problems == [
        "x.yaml:4: unknown parameter 'gian': lvs_controller declares no such name (nearest declared name: 'gain')",
        "x.yaml:6: parameter stale_frames = -1.0 is out of range: must be >= 1 [camera periods]",
        "x.yaml:8: j3_margin has no comment above it",
        "x.yaml:10: max_velocity = [1, 1.0, 1.0] mixes integers and floats (rcl refuses the file: write 1.0, not 1)",
    ]


def test_yaml_checker_comment_rules_for_runs_of_keys(tmp_path):
    problems = yaml_problems(tmp_path, BLOB_TRACKER, """\
        blob_tracker:
          ros__parameters:
            # tip marker thresholds: a pair (low / high) under one comment
            tip_hsv_low: [20, 150, 100]
            tip_hsv_high: [35, 255, 255]
            # smallest blob [px^2]
            min_area: 6.0
            max_unmatched: 4
            # ring | blob
            target_model: ring
            target_hsv_low: [170, 150, 80]
        """)
    # max_unmatched: not named; target_hsv_low: differs from target_model, but not as a pair
    assert problems == ["x.yaml:8: max_unmatched has no comment above it",
                        "x.yaml:11: target_hsv_low has no comment above it"]
    problems = yaml_problems(tmp_path, BLOB_TRACKER, """\
        blob_tracker:
          ros__parameters:
            # smallest blob [px^2]; max_unmatched: frames kept per side
            min_area: 6.0
            max_unmatched: 4
        """)
    assert problems == []


def test_yaml_checker_finds_rules_and_structure(tmp_path):
    problems = yaml_problems(tmp_path, BLOB_TRACKER, """\
        blob_tracker:
          ros__parameters:
            # tip low
            tip_hsv_low: [20, 200, 100]
            # tip high
            tip_hsv_high: [35, 100, 255]
        """)
    assert len(problems) == 1 and "low <= high" in problems[0]
    assert "no blob_tracker: ros__parameters: section" in yaml_problems(tmp_path, BLOB_TRACKER, """\
        blob_trackr:
          ros__parameters: {}
        """)[-1]
