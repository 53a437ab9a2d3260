"""``dex run --mcap``: the file read back with the ``mcap`` reader - channels, schemas, one
message per plan step, timestamps from ``t``, values equal to the plan's (the ``/tf`` tree
composed gives the plan's fingertip frames), messages valid against the schemas embedded in the
file."""

import json
import subprocess
import sys
from pathlib import Path

import jsonschema
import numpy as np
import pytest
from mcap.reader import make_reader
from scipy.spatial.transform import Rotation

from dexlang.compiler import compile_file
from dexlang.errors import DexError
from dexlang.kinematics import HandModel
from dexlang.runtime.foxglove_schemas import SCHEMAS
from dexlang.runtime.mcap_export import FORCE_SCALE, TOPICS, write_mcap

ROOT = Path(__file__).resolve().parents[2]
PROGRAMS = Path(__file__).parent / "programs"


def dex(*args: str) -> subprocess.CompletedProcess:
    return subprocess.run(
        [sys.executable, "-m", "dexlang", *args], cwd=ROOT, capture_output=True, text=True, timeout=300
    )


def read_mcap(path: Path) -> tuple[dict, dict[str, list], dict[str, dict]]:
    """(summary facts, topic -> [(log_time, publish_time, message)], schema name -> schema)."""
    messages: dict[str, list] = {}
    with open(path, "rb") as stream:
        reader = make_reader(stream)
        summary = reader.get_summary()
        schemas = {s.name: json.loads(s.data) for s in summary.schemas.values()}
        facts = {
            "channels": {
                c.topic: (summary.schemas[c.schema_id].name, c.message_encoding)
                for c in summary.channels.values()
            },
            "encodings": {s.name: s.encoding for s in summary.schemas.values()},
            "counts": {
                summary.channels[k].topic: n for k, n in summary.statistics.channel_message_counts.items()
            },
            "metadata": {m.name: m.metadata for m in reader.iter_metadata()},
        }
        for _, channel, message in reader.iter_messages(log_time_order=True):
            messages.setdefault(channel.topic, []).append(
                (message.log_time, message.publish_time, json.loads(message.data))
            )
    return facts, messages, schemas


def stamp_ns(topic: str, message: dict) -> int:
    """A message's own timestamp in ns (every part of a message carries the same)."""
    part = {"/tf": lambda m: m["transforms"][0], "/contact_forces": lambda m: m["entities"][0]}
    stamp = part.get(topic, lambda m: m)(message)["timestamp"]
    return stamp["sec"] * 10**9 + stamp["nsec"]


def matrix(q: dict) -> np.ndarray:
    return Rotation.from_quat([q["x"], q["y"], q["z"], q["w"]]).as_matrix()


def vector(v: dict) -> np.ndarray:
    return np.array([v["x"], v["y"], v["z"]])


def compose(transforms: list[dict], frame: str) -> tuple[np.ndarray, np.ndarray]:
    """The pose of ``frame`` in ``hand`` through the tree's parent links."""
    by_child = {t["child_frame_id"]: t for t in transforms}
    position, rotation = np.zeros(3), np.eye(3)
    while frame != "hand":
        t = by_child[frame]
        r = matrix(t["rotation"])
        position, rotation = vector(t["translation"]) + r @ position, r @ rotation
        frame = t["parent_frame_id"]
    return position, rotation


@pytest.fixture(scope="module")
def peg_export(tmp_path_factory):
    out = tmp_path_factory.mktemp("mcap")
    result = dex(
        "run", "programs/peg_in_hole.dex", "--json", str(out / "plan.json"), "--mcap", str(out / "p.mcap")
    )
    assert result.returncode == 0, result.stderr
    assert f"wrote {out / 'p.mcap'}" in result.stdout
    return json.loads((out / "plan.json").read_text()), *read_mcap(out / "p.mcap")


@pytest.mark.slow
def test_the_file_has_one_message_per_step_on_each_channel(peg_export):
    plan, facts, messages, _ = peg_export
    steps = len(plan["steps"])
    assert steps == 513
    assert facts["channels"] == {topic: (schema, "json") for topic, schema in TOPICS.items()}
    assert set(facts["encodings"].values()) == {"jsonschema"}
    assert facts["counts"] == dict.fromkeys(TOPICS, steps)
    for topic in TOPICS:
        times = [log for log, _, _ in messages[topic]]
        assert times == [round(s["t"] * 1e9) for s in plan["steps"]]
        assert all(log == pub == stamp_ns(topic, m) for log, pub, m in messages[topic])
    meta = facts["metadata"]["dexlang"]
    assert meta["program"] == plan["program"] and meta["method"] == "lp" and meta["fingers"] == "f1,f2,f3"


@pytest.mark.slow
def test_messages_are_valid_against_the_embedded_schemas(peg_export):
    _, _, messages, schemas = peg_export
    assert schemas == SCHEMAS
    for topic, schema in TOPICS.items():
        for k in (0, len(messages[topic]) // 2, -1):
            jsonschema.validate(messages[topic][k][2], schemas[schema])
    # the validation can fail: a transform without its rotation is refused
    broken = json.loads(json.dumps(messages["/tf"][0][2]))
    del broken["transforms"][0]["rotation"]
    with pytest.raises(jsonschema.ValidationError):
        jsonschema.validate(broken, schemas["foxglove.FrameTransforms"])


@pytest.mark.slow
def test_joint_states_are_the_plans_angles_and_torques(peg_export):
    plan, _, messages, _ = peg_export
    names = [f"{f['name']}/{j}" for f in plan["hand"]["fingers"] for j in f["joints"]]
    for step, (_, _, message) in zip(plan["steps"], messages["/joint_states"], strict=True):
        assert message["name"] == names
        assert message["position"] == [a for finger in step["joints"] for a in finger]
        assert message["effort"] == [t for finger in step["joint_torques"] for t in finger]


def test_poses_are_the_plans(peg_export):
    plan, _, messages, _ = peg_export
    for k in range(0, len(plan["steps"]), 17):
        step = plan["steps"][k]
        pose = messages["/object_pose"][k][2]
        assert pose["frame_id"] == "hand"
        assert vector(pose["pose"]["position"]).tolist() == step["object_pose"]["position"]
        np.testing.assert_allclose(
            matrix(pose["pose"]["orientation"]), step["object_pose"]["rotation"], atol=1e-12
        )
        tips = messages["/fingertip_poses"][k][2]["poses"]
        for tip, expected in zip(tips, step["fingertips"], strict=True):
            assert vector(tip["position"]).tolist() == expected["position"]
            np.testing.assert_allclose(matrix(tip["orientation"]), expected["rotation"], atol=1e-12)


def test_the_link_tree_composes_to_the_plans_fingertips(peg_export):
    plan, _, messages, _ = peg_export
    for k in range(0, len(plan["steps"]), 23):
        step, transforms = plan["steps"][k], messages["/tf"][k][2]["transforms"]
        # three joints and a tip per finger, then the object
        assert len(transforms) == 3 * 4 + 1
        assert [t["child_frame_id"] for t in transforms[:4]] == ["f1/th1", "f1/th2", "f1/th3", "f1/tip"]
        assert [t["parent_frame_id"] for t in transforms[:4]] == ["hand", "f1/th1", "f1/th2", "f1/th3"]
        for finger, expected in zip(plan["hand"]["fingers"], step["fingertips"], strict=True):
            position, rotation = compose(transforms, f"{finger['name']}/tip")
            np.testing.assert_allclose(position, expected["position"], atol=1e-12)
            np.testing.assert_allclose(rotation, expected["rotation"], atol=1e-12)
        position, rotation = compose(transforms, "object")
        np.testing.assert_allclose(position, step["object_pose"]["position"], atol=1e-15)
        np.testing.assert_allclose(rotation, step["object_pose"]["rotation"], atol=1e-12)


def test_contact_arrows_end_on_the_contact_and_scale_with_the_force(peg_export):
    plan, _, messages, _ = peg_export
    for k in (0, 300, 512):
        entities = messages["/contact_forces"][k][2]["entities"]
        contacts = plan["steps"][k]["contacts"]
        assert [e["id"] for e in entities] == ["contact/f1", "contact/f2", "contact/f3"]
        for entity, contact in zip(entities, contacts, strict=True):
            assert entity["frame_id"] == "hand"
            (arrow,) = entity["arrows"]
            length = arrow["shaft_length"] + arrow["head_length"]
            direction = matrix(arrow["pose"]["orientation"]) @ [1.0, 0.0, 0.0]
            head = vector(arrow["pose"]["position"]) + length * direction
            np.testing.assert_allclose(head, contact["point"], atol=1e-12)
            np.testing.assert_allclose(length / FORCE_SCALE * direction, contact["force"], atol=1e-9)
    # the same colours as the preview: f1 red
    arrow = messages["/contact_forces"][0][2]["entities"][0]["arrows"][0]
    assert (arrow["color"]["r"], arrow["color"]["g"], arrow["color"]["b"]) == pytest.approx(
        (228 / 255, 26 / 255, 28 / 255)
    )


@pytest.mark.slow
@pytest.mark.parametrize(
    ("name", "fingers"),
    [
        ("urdf_hand_ball.dex", ["index", "middle", "ring", "thumb"]),
        ("urdf_upright_hand.dex", ["index", "middle", "thumb"]),  # placed: root, tip offsets
    ],
)
def test_a_urdf_hand_exports_its_link_tree(planned, plan_json, tmp_path, name, fingers):
    path = ROOT / "programs" / name
    plan = plan_json(path)
    program = compile_file(path)
    hand = HandModel.from_def(program.hand, path.parent)
    write_mcap(planned(path), tmp_path / "u.mcap", hand)
    facts, messages, _ = read_mcap(tmp_path / "u.mcap")
    assert facts["counts"] == dict.fromkeys(TOPICS, len(plan["steps"]))
    step, transforms = plan["steps"][-1], messages["/tf"][-1][2]["transforms"]
    assert transforms[0]["child_frame_id"] == "index/index_abduction"
    for finger, expected in zip(fingers, step["fingertips"], strict=True):
        position, rotation = compose(transforms, f"{finger}/tip")
        np.testing.assert_allclose(position, expected["position"], atol=1e-12)
        np.testing.assert_allclose(rotation, expected["rotation"], atol=1e-12)
    # a hand model that is not the plan's is refused
    other = HandModel.from_def(compile_file(ROOT / "programs" / "peg_in_hole.dex").hand)
    with pytest.raises(
        DexError, match=f"the hand model 'karlsruhe' is not the plan's hand '{plan['hand']['name']}'"
    ):
        write_mcap(planned(path), tmp_path / "v.mcap", other)


@pytest.mark.slow
def test_a_failed_plan_exports_its_steps_and_bad_paths_are_usage_errors(tmp_path):
    out = tmp_path / "f.mcap"
    result = dex(
        "run", str(PROGRAMS / "free_collision.dex"), "--json", str(tmp_path / "f.json"), "--mcap", str(out)
    )
    assert result.returncode == 1 and "Traceback" not in result.stderr
    plan = json.loads((tmp_path / "f.json").read_text())
    assert read_mcap(out)[0]["counts"] == dict.fromkeys(TOPICS, len(plan["steps"]))
    folder = dex("run", str(PROGRAMS / "guard_never.dex"), "--mcap", str(tmp_path))
    assert folder.returncode == 2
    assert f"error: --mcap {tmp_path}: is a folder, not a file" in folder.stderr
    missing = dex("run", str(PROGRAMS / "guard_never.dex"), "--mcap", str(tmp_path / "no" / "p.mcap"))
    assert (
        missing.returncode == 2
        and f"error: --mcap {tmp_path / 'no' / 'p.mcap'}: there is no folder {tmp_path / 'no'}"
        in missing.stderr
    )


def test_a_finger_that_lets_go_keeps_its_entity_without_an_arrow(planned, plan_json, tmp_path):
    path = PROGRAMS / "regrasp_pair.dex"
    plan = plan_json(path)
    write_mcap(planned(path), tmp_path / "r.mcap", HandModel.from_def(compile_file(path).hand))
    _, messages, _ = read_mcap(tmp_path / "r.mcap")
    second = plan["moves"][1]
    for k, step in enumerate(plan["steps"]):
        entities = {e["id"]: e for e in messages["/contact_forces"][k][2]["entities"]}
        assert list(entities) == ["contact/f1", "contact/f2", "contact/f3"]
        contacts = {c["finger"]: c for c in step["contacts"]}
        for finger in ("f1", "f2", "f3"):
            arrows = entities[f"contact/{finger}"]["arrows"]
            assert len(arrows) == (finger in contacts)
        assert (k >= second["first_step"]) == ("f3" not in contacts)
        f3_torques = step["joint_torques"][2] if "f3" in contacts else [0.0] * 3  # no contact, no torque
        assert messages["/joint_states"][k][2]["effort"][6:] == f3_torques


@pytest.mark.parametrize("direction", [(1, 0, 0), (-1, 0, 0), (0, 1, 0), (0, 0, -1), (0.3, -0.4, 0.866)])
def test_an_arrow_points_along_its_force_in_every_direction(direction):
    from dexlang.runtime.mcap_export import _arrow_orientation

    d = np.asarray(direction, dtype=float) / np.linalg.norm(direction)
    r = _arrow_orientation(d)
    np.testing.assert_allclose(r @ [1.0, 0.0, 0.0], d, atol=1e-12)
    np.testing.assert_allclose(r @ r.T, np.eye(3), atol=1e-12)
    assert np.linalg.det(r) == pytest.approx(1.0)


def test_a_plan_read_back_from_its_file_exports_the_same_messages(planned, plan_json, tmp_path):
    """One reader: the export of the runtime's plan and of the same plan read back from its JSON
    are message for message the same."""
    from dexlang.plan import read_plan

    path = PROGRAMS / "regrasp_pair.dex"
    hand = HandModel.from_def(compile_file(path).hand)
    write_mcap(planned(path), tmp_path / "a.mcap", hand)
    write_mcap(read_plan(plan_json(path)), tmp_path / "b.mcap", hand)
    assert read_mcap(tmp_path / "a.mcap")[1] == read_mcap(tmp_path / "b.mcap")[1]
