"""``legsim export mcap RUN``: the run reads back with the mcap reader — the channels and schemas
docs/interfaces.md lists, one message per logged row (the scene one more: the static terrain and
robot), log times equal to the logged simulated times, the trunk's transform and the IMU equal to
the time series, the summary as metadata — and the shipped Foxglove layout names those topics."""

import json
from pathlib import Path

import numpy as np
import pyarrow.parquet as pq
import pytest
from cli_runner import legsim_inline, legsim_process
from google.protobuf import descriptor_pb2, descriptor_pool, message_factory
from mcap.reader import make_reader

ROOT = Path(__file__).resolve().parents[1]
EXPECTED = {"/tf": "foxglove.FrameTransforms", "/joint_states": "foxglove.JointStates", "/imu": "legsim.Imu",
            "/scene": "foxglove.SceneUpdate"}


@pytest.fixture(scope="module")
def exported(tmp_path_factory) -> tuple[Path, Path]:
    out = tmp_path_factory.mktemp("mcap")
    done = legsim_process("run", "--duration", "0.5", "--out", str(out), cwd=out)
    assert done.returncode == 0, done.stderr
    run = Path(done.stdout.strip().splitlines()[-1])
    exported = legsim_process("export", "mcap", str(run), cwd=out)
    assert exported.returncode == 0, exported.stderr
    assert exported.stdout.strip() == str(run / "run.mcap")
    return run, run / "run.mcap"


def _decoder(schema):
    """A protobuf message class for an MCAP schema record (a serialized FileDescriptorSet)."""
    files = descriptor_pb2.FileDescriptorSet.FromString(schema.data)
    pool = descriptor_pool.DescriptorPool()
    for f in files.file:
        pool.Add(f)
    return message_factory.GetMessageClass(pool.FindMessageTypeByName(schema.name))


def test_channels_counts_timestamps_and_content_read_back(exported):
    run, path = exported
    table = pq.read_table(run / "timeseries.parquet").to_pydict()
    t_ns = np.round(np.array(table["time_s"]) * 1e9).astype(np.int64)
    with path.open("rb") as f:
        reader = make_reader(f)
        summary = reader.get_summary()
        topics = {c.topic: summary.schemas[c.schema_id].name for c in summary.channels.values()}
        counts = {c.topic: summary.statistics.channel_message_counts[c.id] for c in summary.channels.values()}
        assert topics == EXPECTED
        rows = len(t_ns)  # 0.5 s at 200 Hz and the final row: 101
        assert rows == 101 and counts == {"/tf": rows, "/joint_states": rows, "/imu": rows, "/scene": rows + 1}
        times = {topic: [] for topic in EXPECTED}
        first = {}
        for schema, channel, message in reader.iter_messages():
            times[channel.topic].append(message.log_time)
            first.setdefault(channel.topic, (schema, message))
        for topic in ("/tf", "/joint_states", "/imu"):
            np.testing.assert_array_equal(times[topic], t_ns)
        assert times["/scene"] == [t_ns[0], *t_ns]
        schema, message = first["/tf"]
        trunk = _decoder(schema).FromString(message.data).transforms[0]
        assert trunk.parent_frame_id == "world"
        assert [trunk.translation.x, trunk.translation.z] == [table["base_pos_w_x_m"][0], table["base_pos_w_z_m"][0]]
        imu = json.loads(first["/imu"][1].data)
        assert imu["specific_force_mps2"]["z"] == table["imu_accel_b_z_mps2"][0]
        joint_names = [n[: -len("_q_rad")] for n in table if n.endswith("_q_rad")]
        joints = _decoder(first["/joint_states"][0]).FromString(first["/joint_states"][1].data).joints
        assert [j.name for j in joints] == joint_names and joints[2].position == table[f"{joint_names[2]}_q_rad"][0]
        metadata = {m.name: m.metadata for m in reader.iter_metadata()}
    run_summary = json.loads((run / "summary.json").read_text())
    assert json.loads(metadata["summary"]["status"]) == run_summary["status"]
    assert metadata["config"]["config.toml"] == (run / "config.toml").read_text()


def test_the_foxglove_layout_names_the_exported_topics():
    layout = (ROOT / "docs" / "foxglove-layout.json").read_text()
    json.loads(layout)
    for topic in EXPECTED:
        assert f'"{topic}' in layout


def test_a_folder_that_is_not_a_run_is_refused(tmp_path, capsys):
    code, out, err = legsim_inline(["export", "mcap", str(tmp_path)], capsys)
    assert code == 2 and out == "" and err.startswith("legsim: error: RUN") and "not a run folder" in err
    assert len(err.splitlines()) == 1 and list(tmp_path.iterdir()) == []
