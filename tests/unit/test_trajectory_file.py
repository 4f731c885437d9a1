"""Trajectory files: what loads, and the one-line message for every kind of bad input."""

from __future__ import annotations

import json
import math
import os
import re
import tempfile
from pathlib import Path

import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from asimov_cli.model.joints import DEFAULT_LIMITS, JOINT_INDEX, JOINT_NAMES, ankle_motors
from asimov_cli.motion import trajectory_file
from asimov_cli.motion.trajectory_file import TrajectoryFileError, load_trajectory

CSV_OK = "# a comment\nt,R_Elbow,R_Shoulder_Roll\n\n0.0,-0.3,0.15\n  # another\n1.5,-1.2,1.2\n"


def write(tmp_path: Path, name: str, content: str | bytes) -> Path:
    path = tmp_path / name
    if isinstance(content, bytes):
        path.write_bytes(content)
    else:
        path.write_text(content, encoding="utf-8")
    return path


def json_text(keyframes: object = None, **top: object) -> str:
    if keyframes is None:
        keyframes = [
            {"t": 0.0, "positions": {"R_Elbow": -0.3}},
            {"t": 1.0, "positions": {"R_Elbow": -1.0}},
        ]
    return json.dumps({"keyframes": keyframes, **top})


def full(**values: float) -> list[float]:
    pose = [0.0] * 25
    for name, value in values.items():
        pose[JOINT_INDEX[name]] = value
    return pose


def refused(path: Path, **kwargs: bool) -> str:
    with pytest.raises(TrajectoryFileError) as caught:
        load_trajectory(path, **kwargs)
    message = str(caught.value)
    assert "\n" not in message
    assert message.startswith(f"{path}: ")
    assert caught.value.exit_code == 2
    return message


# ----------------------------------------------------------------- loading


def test_a_csv_file_loads_in_firmware_column_order_with_its_lines(tmp_path: Path) -> None:
    frames = load_trajectory(write(tmp_path, "arm.csv", CSV_OK))
    assert frames.names == ("R_Shoulder_Roll", "R_Elbow")  # firmware order, not file order
    assert frames.times.tolist() == [0.0, 1.5]
    assert frames.positions.tolist() == [[0.15, -0.3], [1.2, -1.2]]
    assert frames.lines == (4, 6)
    assert frames.where(1) == "line 6"
    assert frames.kp is None and frames.kd is None and not frames.upper_only


def test_csv_with_a_bom_and_crlf_line_ends_loads(tmp_path: Path) -> None:
    text = "\ufefft,R_Elbow\r\n0,-0.3\r\n1,-0.5\r\n"
    frames = load_trajectory(write(tmp_path, "a.CSV", text.encode("utf-8")))
    assert frames.positions[:, 0].tolist() == [-0.3, -0.5]


def test_a_json_file_with_names_gains_and_upper_only_loads(tmp_path: Path) -> None:
    kp = {name: 40.0 for name in JOINT_NAMES}
    text = json_text(upper_only=True, kp=kp, kd=[1.0] * 25, description="wave")
    frames = load_trajectory(write(tmp_path, "w.json", text))
    assert frames.names == ("R_Elbow",)
    assert frames.kp == (40.0,) * 25 and frames.kd == (1.0,) * 25
    assert frames.upper_only and frames.lines is None and frames.where(0) == "keyframe 1"


def test_json_positions_may_list_all_25_in_firmware_order(tmp_path: Path) -> None:
    a, b = ankle_motors(-0.1, 0.0)
    pose = full(L_Knee=0.5, L_Ankle_A=a, L_Ankle_B=b)
    frames = load_trajectory(write(tmp_path, "f.json", json_text([{"t": 0, "positions": pose}])))
    assert frames.joints == tuple(range(25))
    assert frames.positions[0].tolist() == pose


def test_the_upper_only_option_marks_a_file_that_names_no_leg(tmp_path: Path) -> None:
    assert load_trajectory(write(tmp_path, "a.csv", CSV_OK), upper_only=True).upper_only


def test_loaded_arrays_cannot_be_changed(tmp_path: Path) -> None:
    frames = load_trajectory(write(tmp_path, "a.csv", CSV_OK))
    with pytest.raises(ValueError):
        frames.positions[0, 0] = 9.0


_UPPER = [JOINT_NAMES[i] for i in range(12, 25)]


@st.composite
def trajectories(draw: st.DrawFn) -> tuple[list[str], list[float], list[list[float]]]:
    names = draw(st.lists(st.sampled_from(_UPPER), min_size=1, max_size=5, unique=True))
    steps = draw(st.lists(st.floats(0.01, 10.0), min_size=1, max_size=6))
    times = [round(sum(steps[:k]), 3) for k in range(len(steps))]
    if len(set(times)) != len(times):
        times = [float(k) for k in range(len(steps))]
    rows = []
    for _ in times:
        row = []
        for name in names:
            limit = DEFAULT_LIMITS[name]
            assert limit is not None
            row.append(draw(st.floats(limit.low, limit.high)))
        rows.append(row)
    return names, times, rows


@settings(max_examples=40, deadline=None)
@given(trajectories())
def test_any_valid_trajectory_loads_the_same_from_csv_and_json(
    case: tuple[list[str], list[float], list[list[float]]],
) -> None:
    names, times, rows = case
    csv_text = "t," + ",".join(names) + "\n"
    csv_text += "".join(
        f"{t!r}," + ",".join(map(repr, row)) + "\n" for t, row in zip(times, rows, strict=True)
    )
    keyframes = [
        {"t": t, "positions": dict(zip(names, row, strict=True))}
        for t, row in zip(times, rows, strict=True)
    ]
    with tempfile.TemporaryDirectory() as folder:
        from_csv = load_trajectory(write(Path(folder), "x.csv", csv_text))
        from_json = load_trajectory(write(Path(folder), "x.json", json_text(keyframes)))
    for frames in (from_csv, from_json):
        assert frames.names == tuple(sorted(names, key=JOINT_INDEX.__getitem__))
        assert frames.times.tolist() == times
        for k, row in enumerate(rows):
            by_name = dict(zip(frames.names, frames.positions[k].tolist(), strict=True))
            assert by_name == dict(zip(names, row, strict=True))


# --------------------------------------------------------- bad files, any format


def test_a_missing_file(tmp_path: Path) -> None:
    assert refused(tmp_path / "nope.json").endswith(": no such file")


def test_a_directory(tmp_path: Path) -> None:
    (tmp_path / "dir.json").mkdir()
    assert "is a directory" in refused(tmp_path / "dir.json")
    assert "is a directory" in refused(tmp_path)


def test_a_pipe_is_not_read(tmp_path: Path) -> None:
    os.mkfifo(tmp_path / "pipe.csv")  # reading it would block until someone writes
    assert refused(tmp_path / "pipe.csv").endswith(": is not a regular file")


def test_an_unknown_extension(tmp_path: Path) -> None:
    message = refused(write(tmp_path, "t.yaml", "t: 0"))
    assert "unknown trajectory format '.yaml'; name it .json or .csv" in message


@pytest.mark.parametrize("name", ["e.json", "e.csv"])
@pytest.mark.parametrize("content", ["", "  \n\n"])
def test_an_empty_file(tmp_path: Path, name: str, content: str) -> None:
    assert refused(write(tmp_path, name, content)).endswith(": is empty")


def test_a_binary_file(tmp_path: Path) -> None:
    message = refused(write(tmp_path, "b.csv", b"t,R_Elbow\n\x00\x01\x02"))
    assert message.endswith("is a binary file, not JSON or CSV text")


def test_a_file_that_is_not_utf8(tmp_path: Path) -> None:
    message = refused(write(tmp_path, "l.csv", "t,R_Elbow\n0,-0.3 é\n".encode("latin-1")))
    assert message.endswith("is not UTF-8 text (byte 0xe9 at offset 17)")


def test_a_file_over_the_size_limit(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.setattr(trajectory_file, "MAX_FILE_BYTES", 2**20)
    path = write(tmp_path, "big.csv", "t,R_Elbow\n" + "#" * 2**20 + "\n")
    assert "over the 1 MiB limit" in refused(path)


# ---------------------------------------------------------------------- JSON

BAD_JSON = {
    "malformed": ('{"keyframes": [', r"line 1 column 16: malformed JSON: Expecting value$"),
    "not an object": ("[1, 2]", r": must hold a JSON object with a keyframes list$"),
    "unknown key": (json_text(loop=True), r"unknown key 'loop' in the trajectory \(allowed: "),
    "no keyframes key": ('{"upper_only": false}', r": needs a keyframes list$"),
    "no keyframes": (json_text([]), r": has no keyframes$"),
    "NaN": (
        '{"keyframes": [{"t": 0, "positions": {"R_Elbow": NaN}}]}',
        r"malformed JSON: NaN is not a finite number$",
    ),
    "huge number": (
        '{"keyframes": [{"t": 0, "positions": {"R_Elbow": -1e999}}]}',
        r": keyframe 1: R_Elbow=-inf is not a finite number$",
    ),
    "duplicate joint": (
        '{"keyframes": [{"t": 0, "positions": {"R_Elbow": -1, "R_Elbow": -2}}]}',
        r"malformed JSON: key 'R_Elbow' appears twice in one object$",
    ),
    "bool as number": (
        json_text([{"t": True, "positions": {"R_Elbow": -1}}]),
        r": keyframe 1: t must be a number, got true$",
    ),
    "string as number": (
        json_text([{"t": 0, "positions": {"R_Elbow": "-1"}}]),
        r": keyframe 1: R_Elbow must be a number, got \"-1\"$",
    ),
    "unknown joint": (
        json_text([{"t": 0, "positions": {"R_Elbo": -1}}]),
        r": keyframe 1: unknown joint 'R_Elbo' \(see the firmware-order table\)$",
    ),
    "no joint": (json_text([{"t": 0, "positions": {}}]), r": keyframe 1: names no joint$"),
    "24 positions": (
        json_text([{"t": 0, "positions": [0.0] * 24}]),
        r": keyframe 1: positions has 24 values, it needs 25$",
    ),
    "keyframe key": (
        json_text([{"t": 0, "positions": {"R_Elbow": -1}, "dt": 1}]),
        r": keyframe 1: unknown key 'dt' in a keyframe \(allowed: t, positions\)$",
    ),
    "keyframe without t": (json_text([{"positions": {"R_Elbow": -1}}]), r"keyframe 1: has no t$"),
    "other joints later": (
        json_text([{"t": 0, "positions": {"R_Elbow": -1}}, {"t": 1, "positions": {"L_Elbow": 1}}]),
        r": keyframe 2: names L_Elbow, unlike keyframe 1 \(every keyframe names the same",
    ),
    "a joint missing later": (
        json_text(
            [
                {"t": 0, "positions": {"R_Elbow": -1, "R_Wrist_Yaw": 0}},
                {"t": 1, "positions": {"R_Elbow": -1}},
            ]
        ),
        r": keyframe 2: does not name R_Wrist_Yaw, unlike keyframe 1",
    ),
    "upper_only not bool": (json_text(upper_only="yes"), r": upper_only must be true or false$"),
    "kp of 24": (json_text(kp=[1.0] * 24), r": kp has 24 values, it needs 25$"),
    "kp missing a joint": (
        json_text(kp={n: 1.0 for n in JOINT_NAMES[:-1]}),
        r": kp must name all 25 joints; missing Neck_Pitch$",
    ),
    "kp over 500": (json_text(kp=full(L_Knee=600.0)), r": kp L_Knee=600 is outside 0..500$"),
    "kd over 5": (json_text(kd=[6.0] * 25), r": kd L_Hip_Pitch=6 is outside 0..5$"),
    "negative kd": (json_text(kd=full(Neck_Yaw=-1.0)), r": kd Neck_Yaw=-1 is outside 0..5$"),
}


@pytest.mark.parametrize(("text", "pattern"), BAD_JSON.values(), ids=BAD_JSON.keys())
def test_bad_json_gives_one_line_naming_the_place(tmp_path: Path, text: str, pattern: str) -> None:
    path = write(tmp_path, "bad.json", text)
    message = refused(path)
    assert re.search(pattern, message), message


# ----------------------------------------------------------------------- CSV

BAD_CSV = {
    "no header": ("# only a comment\n", r"bad.csv: has no header line \(t, then joint names\)$"),
    "header not t": ("time,R_Elbow\n0,-1\n", r": line 1: the header must be t, then joint names$"),
    "header only t": ("t\n0\n", r": line 1: names no joint$"),
    "unknown column": ("t,R_Elbow,Tail\n", r": line 1: unknown joint 'Tail'"),
    "duplicate column": ("t,R_Elbow,R_Elbow\n", r": line 1: joint R_Elbow is named twice$"),
    "header without rows": ("t,R_Elbow\n\n# none\n", r"bad.csv: has no keyframes$"),
    "short row": ("t,R_Elbow,R_Wrist_Yaw\n0,-1\n", r": line 2: 2 values, but the header has 3"),
    "not a number": ("t,R_Elbow\n0,-1\n1,abc\n", r": line 3: R_Elbow value 'abc' is not a number$"),
    "nan": ("t,R_Elbow\n0,nan\n", r": line 2: R_Elbow=nan is not a finite number$"),
    "infinite t": ("t,R_Elbow\n-inf,-1\n", r": line 2: t=-inf is not a finite number$"),
    "huge": ("t,R_Elbow\n0,1e999\n", r": line 2: R_Elbow=1e999 is not a finite number$"),
    "underscore digits": ("t,R_Elbow\n0,-1_0\n", r": line 2: R_Elbow value '-1_0' is not a number"),
    "empty value": ("t,R_Elbow\n0,\n", r": line 2: no value for R_Elbow$"),
    "bad quoting": ('t,"R_Elbow\n', r": line 1: malformed CSV: unexpected end of data$"),
}


@pytest.mark.parametrize(("text", "pattern"), BAD_CSV.values(), ids=BAD_CSV.keys())
def test_bad_csv_gives_one_line_naming_the_line(tmp_path: Path, text: str, pattern: str) -> None:
    message = refused(write(tmp_path, "bad.csv", text))
    assert re.search(pattern, message), message


# ------------------------------------------------------- values, both formats

BAD_VALUES = {
    "over a limit": (
        "t,R_Elbow\n0,-0.3\n1,0.2\n",
        r": line 3: R_Elbow=0\.200 rad is outside its limit -2\.4435\.\.0$",
    ),
    "ankle motor range": (
        "t,L_Ankle_A,L_Ankle_B\n0,0.8,-0.8\n",
        r": line 2: L_Ankle_A=0\.800 rad is outside its limit -0\.787\.\.0\.787$",
    ),
    "ankle roll": (
        "t,L_Ankle_A,L_Ankle_B\n0,-0.2,-0.2\n",
        r": line 2: L_Ankle roll=0\.250 rad is outside its limit -0\.1\.\.0\.1 "
        r"\(from L_Ankle_A=-0\.200, L_Ankle_B=-0\.200\)$",
    ),
    "one ankle motor": (
        "t,R_Ankle_B\n0,0.1\n",
        r"bad.csv: names R_Ankle_B without R_Ankle_A: an ankle's two motors set its pitch",
    ),
    "negative t": ("t,R_Elbow\n-1,-0.3\n", r": line 2: t=-1 s is outside 0\.\.3600 s$"),
    "too late": ("t,R_Elbow\n3601,-0.3\n", r": line 2: t=3601 s is outside 0\.\.3600 s$"),
    "same t": (
        "t,R_Elbow\n0,-0.3\n# x\n0,-0.4\n",
        r": line 4: t=0 s does not come after t=0 s of the keyframe before \(times must",
    ),
    "t going back": (
        "t,R_Elbow\n0,-0.3\n2,-0.4\n1,-0.5\n",
        r": line 4: t=1 s does not come after t=2",
    ),
    "upper only with a leg": (
        json_text([{"t": 0, "positions": {"R_Elbow": -0.3, "R_Knee": -0.5}}], upper_only=True),
        r"bad.json: is upper-body only, yet names the leg joint R_Knee$",
    ),
    "limit in json": (
        json_text(
            [{"t": 0, "positions": {"R_Elbow": -0.3}}, {"t": 1, "positions": {"R_Elbow": -3}}]
        ),
        r": keyframe 2: R_Elbow=-3\.000 rad is outside its limit",
    ),
}


@pytest.mark.parametrize(("text", "pattern"), BAD_VALUES.values(), ids=BAD_VALUES.keys())
def test_bad_values_name_the_joint_value_and_limit(tmp_path: Path, text: str, pattern: str) -> None:
    name = "bad.json" if text.startswith("{") else "bad.csv"
    message = refused(write(tmp_path, name, text))
    assert re.search(pattern, message), message


def test_the_upper_only_option_refuses_a_file_with_legs(tmp_path: Path) -> None:
    path = write(tmp_path, "legs.csv", "t,L_Knee\n0,0.5\n")
    assert "is upper-body only, yet names the leg joint L_Knee" in refused(path, upper_only=True)


def test_a_limit_exactly_at_the_published_value_loads(tmp_path: Path) -> None:
    a, b = ankle_motors(0.35, -0.1)
    text = f"t,R_Elbow,L_Ankle_A,L_Ankle_B\n0,-2.4435,{a!r},{b!r}\n"
    frames = load_trajectory(write(tmp_path, "edge.csv", text))
    assert math.isclose(frames.positions[0, 0], a)
