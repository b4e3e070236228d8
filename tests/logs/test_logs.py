"""Episode logs: exact round trip, byte-identical reruns, schemas, clear errors on bad files."""

import numpy as np
import pytest
from mcap.reader import make_reader

from museum.logs.reader import LogError, read_episode, read_summary
from museum.logs.schemas import LEARN_ONLY_TOPICS, TOPICS
from museum.logs.writer import write_episode
from museum.model.episode import run_episode
from museum.model.metrics import episode_metrics


@pytest.fixture
def learn_log(tmp_path, small_cfg):
    cfg = small_cfg("learn", steps=1200)
    result = run_episode(cfg, 0, record=True)
    path = tmp_path / "ep_000.mcap"
    write_episode(path, cfg, result, config_yaml="mode:\n  name: learn\n")
    return cfg, result, path


def test_round_trip_exact(learn_log):
    cfg, result, path = learn_log
    log = read_episode(path)
    for name in ("robot_xy", "target_xy", "observed", "weight", "state"):
        np.testing.assert_array_equal(getattr(log, name), getattr(result.trace, name))
    assert len(log.decisions) == result.trace.decisions.shape[0]
    np.testing.assert_array_equal(log.decisions["step"].to_numpy(), result.trace.decisions[:, 0])
    np.testing.assert_array_equal(np.array(log.decisions["q"].tolist()), result.trace.decisions[:, -3:])
    assert log.summary["row"]["waste_pct"] == pytest.approx(result.metrics["waste_pct"])
    assert episode_metrics(log.observed, 1) == pytest.approx(result.metrics)
    assert log.config_yaml.startswith("mode:")
    assert log.episode_meta["index"] == "0"
    # every weight change is an event; replaying them rebuilds the full-rate weights
    w = np.zeros_like(log.weight)
    for step, robot, weight in log.weights[["step", "robot", "weight"]].itertuples(index=False):
        w[step:, robot] = weight
    np.testing.assert_array_equal(w, log.weight)


def test_every_topic_has_its_schema(learn_log):
    _, _, path = learn_log
    with open(path, "rb") as f:
        reader = make_reader(f)
        summary = reader.get_summary()
        found = {c.topic: summary.schemas[c.schema_id] for c in summary.channels.values()}
        assert summary.chunk_indexes and all(ci.compression == "zstd" for ci in summary.chunk_indexes)
    assert set(found) == set(TOPICS)
    for topic, schema in found.items():
        assert schema.name == TOPICS[topic]
        assert schema.encoding in ("protobuf", "jsonschema") and len(schema.data) > 20


def test_heuristic_log_has_no_learning_topics(tmp_path, small_cfg):
    cfg = small_cfg("all", steps=600)
    path = tmp_path / "ep.mcap"
    write_episode(path, cfg, run_episode(cfg, 0, record=True))
    assert not set(LEARN_ONLY_TOPICS) & set(read_episode(path).topics)


def test_same_seed_same_bytes(tmp_path, small_cfg):
    cfg = small_cfg("learn", steps=800)
    a, b = tmp_path / "a.mcap", tmp_path / "b.mcap"
    write_episode(a, cfg, run_episode(cfg, 3, record=True))
    write_episode(b, cfg, run_episode(cfg, 3, record=True))
    assert a.read_bytes() == b.read_bytes()


def test_truncated_file_is_a_clear_error(learn_log, tmp_path):
    _, _, path = learn_log
    cut = tmp_path / "cut.mcap"
    cut.write_bytes(path.read_bytes()[: path.stat().st_size // 2])
    with pytest.raises(LogError, match="cut.mcap"):
        read_episode(cut)
    with pytest.raises(LogError, match="cut.mcap"):
        read_summary(cut)


def test_corrupt_and_foreign_files(learn_log, tmp_path):
    _, _, path = learn_log
    data = bytearray(path.read_bytes())
    data[len(data) // 3] ^= 0xFF  # flip a byte inside a compressed chunk
    bad = tmp_path / "bad.mcap"
    bad.write_bytes(bytes(data))
    with pytest.raises(LogError, match="bad.mcap"):
        read_episode(bad)
    foreign = tmp_path / "notes.mcap"
    foreign.write_text("not an mcap file")
    with pytest.raises(LogError, match="notes.mcap"):
        read_episode(foreign)


def test_reference_readers_decode_every_message(learn_log):
    """The official MCAP reader with the protobuf decoder, using only the schemas in the file."""
    import json

    from mcap.decoder import DecoderFactory as McapDecoderFactory
    from mcap_protobuf.decoder import DecoderFactory

    class JsonDecoder(McapDecoderFactory):
        def decoder_for(self, message_encoding, schema):
            return json.loads if message_encoding == "json" else None

    _, result, path = learn_log
    counts: dict[str, int] = {}
    with open(path, "rb") as f:
        reader = make_reader(f, decoder_factories=[DecoderFactory(), JsonDecoder()])
        for _schema, channel, _message, decoded in reader.iter_decoded_messages():
            counts[channel.topic] = counts.get(channel.topic, 0) + 1
            if channel.topic == "/robots/pose":
                assert decoded.frame_id == "world" and len(decoded.poses) == 2
            if channel.topic == "/robots/decision":
                assert len(decoded.q) == 3 * len(decoded.step)
            if channel.topic == "/episode/summary":
                assert decoded["episode"] == 0
    assert counts["/robots/pose"] == counts["/targets/pose"] == -(-1200 // 200)
    assert counts["/world/state"] == -(-1200 // 1000)


def test_rerun_mcap_loader_accepts_every_channel(learn_log):
    import shutil
    import subprocess
    import sys
    from pathlib import Path

    _, _, path = learn_log
    rerun = shutil.which("rerun") or str(Path(sys.executable).with_name("rerun"))
    proc = subprocess.run([rerun, "mcap", "check", str(path)], capture_output=True, text=True, timeout=120)
    assert proc.returncode == 0, proc.stdout + proc.stderr
    for topic in TOPICS:
        assert "ok" in proc.stdout and topic in proc.stdout


def test_poses_at_every_step(tmp_path, small_cfg):
    cfg = small_cfg("apf", steps=300)
    cfg.record.pose_every = 1
    path = tmp_path / "ep.mcap"
    write_episode(path, cfg, run_episode(cfg, 0, record=True))
    assert read_episode(path).pose_messages == 2 * 300


@pytest.mark.parametrize("mode, pose_every", [("apf", 200), ("learn", 1), ("selective", 37)])
def test_logs_pass_mcap_doctor_with_no_error_or_warning(tmp_path, small_cfg, mode, pose_every):
    """pymcap-cli's doctor checks the container against the MCAP specification, log-time order included."""
    import json
    import shutil
    import subprocess
    import sys
    from pathlib import Path

    from museum.config import RecordConfig
    from museum.jobs.job import episode_path, run_job

    doctor = shutil.which("pymcap-cli") or str(Path(sys.executable).parent / "pymcap-cli")
    cfg = small_cfg(mode, steps=3000, record=RecordConfig(pose_every=pose_every, block_steps=700))
    cfg.episodes = 1
    run_job(cfg, tmp_path)
    out = subprocess.run([doctor, "doctor", "--strict-message-order", "--format", "jsonl",
                          str(episode_path(tmp_path, 0))], capture_output=True, text=True)  # fmt: skip
    lines = [json.loads(line) for line in out.stdout.splitlines() if line.startswith("{")]
    findings = [f for f in lines if f["type"] == "finding" and f["severity"] in ("error", "warning")]
    summary = [f for f in lines if f["type"] == "summary"]
    assert out.returncode == 0 and summary and summary[0]["complete"], out.stdout + out.stderr
    assert not findings, findings


def test_readme_topic_table_matches_a_fresh_log(tmp_path, small_cfg):
    import re
    from pathlib import Path

    from museum.jobs.job import episode_path, run_job

    readme = (Path(__file__).resolve().parents[2] / "README.md").read_text()
    table = dict(re.findall(r"^\| `(/[\w/]+)` \| `([\w.]+)` \((?:protobuf|JSON)\) \|", readme, re.M))
    cfg = small_cfg("learn", steps=500)
    cfg.episodes = 1
    run_job(cfg, tmp_path)
    log = read_episode(episode_path(tmp_path, 0))
    assert table == log.topics == TOPICS
    encodings = {}
    with open(episode_path(tmp_path, 0), "rb") as f:
        for _schema, channel, _ in make_reader(f).iter_messages():
            encodings[channel.topic] = channel.message_encoding
    for topic, enc in encodings.items():
        assert re.search(
            rf"^\| `{re.escape(topic)}` \| `[\w.]+` \({'JSON' if enc == 'json' else 'protobuf'}\)",
            readme,
            re.M,
        )


def test_metrics_from_masks_equal_counting_every_observer():
    """episode_metrics works on the bit masks directly; it equals counting each target's observers bit by
    bit (observers_per_target), exactly, on random masks of 1 to 32 targets."""
    from museum.model.metrics import observers_per_target, popcount

    rng = np.random.default_rng(4)
    for _ in range(50):
        n_t, n_r, steps = int(rng.integers(1, 33)), int(rng.integers(1, 13)), int(rng.integers(1, 400))
        sparse = rng.random((steps, n_r, n_t)) < rng.uniform(0.01, 0.5)
        masks = (sparse * (np.uint64(1) << np.arange(n_t, dtype=np.uint64))).sum(axis=2).astype(np.uint32)
        counts = observers_per_target(masks, n_t)
        seen = (counts > 0).sum(axis=1)
        assert episode_metrics(masks, n_t) == {
            "track_pct": 100.0 * float(np.mean(seen / n_t)),
            "waste_pct": 100.0 * float(np.mean((counts > 1).any(axis=1))),
            "tracked_targets": float(np.mean(seen)),
            "busy_robots": float(np.mean((masks != 0).sum(axis=1))),
        }
        np.testing.assert_array_equal(
            popcount(masks),
            [[bin(int(m)).count("1") for m in row] for row in masks],
        )


def test_a_log_of_many_targets_round_trips_its_mask_words(tmp_path, small_cfg):
    from museum.config import ScenarioConfig

    cfg = small_cfg(
        "learn", steps=300, scenario=ScenarioConfig(name="crowd", arena=6.0, n_robots=4, n_targets=70)
    )
    result = run_episode(cfg, 0, record=True)
    path = tmp_path / "ep.mcap"
    write_episode(path, cfg, result)
    log = read_episode(path)
    assert log.observed.shape == (300, 4, 3)
    np.testing.assert_array_equal(log.observed, result.trace.observed)
    assert episode_metrics(log.observed, 70) == pytest.approx(result.metrics, abs=1e-12)


def test_light_channels_have_chunks_of_their_own(learn_log):
    """The summary and event channels never share a chunk with the full-rate state and poses, so the
    analysis reads a few kB of a log through the chunk index instead of all of it."""
    from museum.logs.schemas import FULL_RATE_TOPICS, LIGHT_TOPICS

    _, _, path = learn_log
    with open(path, "rb") as f:
        summary = make_reader(f).get_summary()
    kinds = []
    for chunk in summary.chunk_indexes:
        topics = {summary.channels[c].topic for c in chunk.message_index_offsets}
        assert topics <= set(LIGHT_TOPICS) or topics <= set(FULL_RATE_TOPICS), topics
        kinds.append(topics <= set(LIGHT_TOPICS))
    assert True in kinds and False in kinds
    assert set(LIGHT_TOPICS) | set(FULL_RATE_TOPICS) == set(TOPICS)


def test_read_events_skips_the_full_rate_chunks_and_matches_the_whole_log(learn_log, tmp_path):
    cfg, result, path = learn_log
    from museum.logs.reader import read_events

    events = read_events(path)
    whole = read_episode(path)
    assert events.summary == whole.summary and events.config_yaml == whole.config_yaml
    assert events.episode_meta == whole.episode_meta
    for topic, frame in (("/robots/decision", whole.decisions), ("/robots/weight", whole.weights),
                         ("/robots/reward", whole.rewards)):  # fmt: skip
        columns = events.events[topic]
        assert set(columns) == set(frame.columns)
        for name, values in columns.items():
            np.testing.assert_array_equal(values, np.array(frame[name].tolist()))
    np.testing.assert_array_equal(events.events["/robots/decision"]["q"], result.trace.decisions[:, -3:])
    # a flipped byte inside a full-rate chunk: the whole read fails on its CRC, the events read never sees it
    with open(path, "rb") as f:
        summary = make_reader(f).get_summary()
    state_channel = next(c.id for c in summary.channels.values() if c.topic == "/world/state")
    full = next(c for c in summary.chunk_indexes if state_channel in c.message_index_offsets)
    data = bytearray(path.read_bytes())
    data[full.chunk_start_offset + full.chunk_length // 2] ^= 0xFF
    bad = tmp_path / "bad_state.mcap"
    bad.write_bytes(bytes(data))
    with pytest.raises(LogError, match="bad_state.mcap"):
        read_episode(bad)
    assert read_events(bad).summary == events.summary


def test_a_row_parses_no_reward_block_and_equals_the_row_from_every_light_channel(learn_log, monkeypatch):
    """The rewards share the decisions' chunks but no column of a row: a row never decodes their blocks,
    and it is the row read from every light channel."""
    import museum.analysis.load as load
    import museum.logs.reader as reader
    from museum.logs.schemas import LIGHT_TOPICS

    cfg, result, path = learn_log
    decoded = []
    columns = reader._event_columns
    monkeypatch.setattr(
        reader, "_event_columns", lambda name, blocks: decoded.append(name) or columns(name, blocks)
    )
    row = load.row_from_log(path)
    assert "museum.Decisions" in decoded and "museum.RobotWeightChanges" in decoded
    assert "museum.Rewards" not in decoded
    monkeypatch.setattr(load, "ROW_TOPICS", LIGHT_TOPICS)
    decoded.clear()
    assert load.row_from_log(path) == row
    assert "museum.Rewards" in decoded


def test_a_row_of_a_log_that_did_not_learn_decodes_no_event_block(tmp_path, small_cfg, monkeypatch):
    """Only learning curves need events: the row of an adjusting team's log (thousands of weight changes)
    decodes none of its blocks, and is the row it was when every block was decoded."""
    import museum.analysis.load as load
    import museum.logs.reader as reader

    cfg = small_cfg("all", steps=1500)
    path = tmp_path / "job" / "episodes" / "ep_000.mcap"
    write_episode(path, cfg, run_episode(cfg, 0, record=True), config_yaml="mode:\n  name: all\n")
    decoded = []
    columns = reader._event_columns
    monkeypatch.setattr(
        reader, "_event_columns", lambda name, blocks: decoded.append(name) or columns(name, blocks)
    )
    row = load.row_from_log(path)
    assert decoded == []
    assert reader.read_events(path).events["/robots/weight"]["step"].size > 100  # there were events
    assert decoded == ["museum.RobotWeightChanges"]
    lazy = reader.read_events
    monkeypatch.setattr(reader, "read_events", lambda *a: (log := lazy(*a)).events and log)  # eager
    assert load.row_from_log(path) == row
    assert decoded.count("museum.RobotWeightChanges") == 2


def test_an_event_block_that_does_not_parse_is_a_clear_error(learn_log, tmp_path):
    """A block whose chunk CRC holds but whose bytes are not a message (another writer's bug): the events,
    the whole log and the row each fail with a LogError naming the file, decoded early or late."""
    from mcap.writer import Writer

    from museum.analysis.load import row_from_log
    from museum.logs.reader import read_events

    cfg, result, good = learn_log
    path = tmp_path / "job" / "episodes" / "broken_block.mcap"
    path.parent.mkdir(parents=True)
    with open(good, "rb") as f:
        reader = make_reader(f)
        messages = [(s, c, m) for s, c, m in reader.iter_messages(log_time_order=False)]
        metadata = [(m.name, dict(m.metadata)) for m in reader.iter_metadata()]
    with open(path, "wb") as stream:
        w = Writer(stream)
        w.start(profile="museum", library="another")
        for name, meta in metadata:
            w.add_metadata(name, meta)
        ids = {}
        for schema, channel, message in messages:
            if channel.topic not in ids:
                sid = w.register_schema(schema.name, schema.encoding, schema.data)
                ids[channel.topic] = w.register_channel(channel.topic, channel.message_encoding, sid)
            data = message.data
            if channel.topic == "/robots/decision" and message.log_time == 0:
                data = data[:-3] + b"\x80\x80\x80"  # the last column's last varint never ends
            w.add_message(ids[channel.topic], message.log_time, data, message.publish_time)
        w.finish()
    events = read_events(path)
    assert events.summary["episode"] == 0  # the summary reads; the events fail when decoded
    with pytest.raises(LogError, match="broken_block.mcap"):
        events.events  # noqa: B018
    with pytest.raises(LogError, match="broken_block.mcap"):
        read_episode(path)
    with pytest.raises(LogError, match="broken_block.mcap"):
        row_from_log(path)


def test_logs_of_the_old_layout_read_the_same(learn_log, tmp_path, monkeypatch):
    """Logs written before the light channels had chunks of their own (every chunk held every topic, in
    time order) give the same events, summary and rows: only slower, since every chunk is read."""
    import museum.logs.writer as writer
    from museum.analysis.load import row_from_log
    from museum.logs.reader import read_events

    cfg, result, path = learn_log

    def mixed(self, w, full_rate):
        for log_time, _, channel_id, data, sequence in sorted(self.messages, key=lambda m: (m[0], m[1])):
            w.add_message(channel_id, log_time, data, log_time, sequence=sequence)

    monkeypatch.setattr(writer._InLogTimeOrder, "write_to", mixed)
    old = tmp_path / "job" / "episodes" / "ep_000.mcap"
    write_episode(old, cfg, result, config_yaml="mode:\n  name: learn\n")
    with open(old, "rb") as f:
        summary = make_reader(f).get_summary()
    assert any(len(c.message_index_offsets) == len(TOPICS) for c in summary.chunk_indexes)  # mixed indeed
    new, before = read_events(path), read_events(old)
    assert before.summary == new.summary
    for topic, columns in new.events.items():
        for name, values in columns.items():
            np.testing.assert_array_equal(before.events[topic][name], values)
    ours = row_from_log(path)
    theirs = row_from_log(old)
    assert {k: v for k, v in theirs.items() if k not in ("path", "job")} == {
        k: v for k, v in ours.items() if k not in ("path", "job")
    }


@pytest.mark.parametrize("name", ["museum.RobotWeightChanges", "museum.Decisions", "museum.Rewards"])
@pytest.mark.parametrize("events", [0, 1, 10, 200])
def test_event_blocks_encode_byte_for_byte_as_protobuf_does(name, events):
    """``encode_block`` is the protobuf library's serialization of the same values: every varint length
    (each 7-bit boundary to 2**32 - 1), negative int32s (ten bytes), short and long columns, floats rounded
    to float32 (-0.0, NaN, infinity), bools, a scalar of 0 left out, empty columns left out."""
    from museum.logs.writer import encode_block
    from tests.conftest import protobuf_block, random_block_values

    rng = np.random.default_rng(events)
    values = random_block_values(name, events, 0 if events == 1 else 19000, rng)
    expected = protobuf_block(name, values)
    assert encode_block(name, **values) == expected


@pytest.mark.parametrize("low, high", [(0, 128), (128, 2**14), (2**14, 2**21), (2**28, 2**32), (-1, 0)])
def test_columns_of_one_varint_length_encode_as_protobuf_does(low, high):
    """A column whose values all take the same number of bytes (a block's steps, mostly) is written in
    one pass per byte: each length from 1 to 5 bytes, and a column of -1 (ten bytes each)."""
    from museum.logs.schemas import message_class
    from museum.logs.writer import encode_block

    rng = np.random.default_rng(low % 1000)
    values = rng.integers(low, high, 500)
    prev = values if low < 0 else np.zeros(500, np.int64)
    step = np.zeros(500, np.int64) if low < 0 else values
    name = "museum.Decisions"
    expected = message_class(name)(step=step.tolist(), prev_state=prev.tolist()).SerializeToString()
    assert encode_block(name, step=step, prev_state=prev) == expected


@pytest.mark.parametrize("first_step, dt", [(0, 0.1), (19000, 0.0), (1000, -0.0)])
def test_world_state_blocks_encode_byte_for_byte_as_protobuf_does(first_step, dt):
    """The state block from numpy buffers is protobuf's own serialization of the same bytes: a dt of
    +0.0 and a first step of 0 are left out, -0.0 is kept, an empty state field is left out."""
    from museum.logs.schemas import WORLD_STATE, message_class
    from museum.logs.writer import encode_block

    rng = np.random.default_rng(first_step)
    arrays = {
        "robot_xy_f32": rng.random((7, 3, 2)).astype("<f4"),
        "target_xy_f32": np.zeros((7, 0, 2), "<f4"),
        "observed_u32": rng.integers(0, 2**32, (7, 3, 1), dtype=np.uint32),
        "weight_f32": rng.random((7, 3)).astype("<f4"),
        "state_u8": rng.integers(0, 256, (7, 3), dtype=np.uint8),
    }
    scalars = {"first_step": first_step, "n_steps": 7, "n_robots": 3, "n_targets": 0, "dt": dt}
    expected = message_class(WORLD_STATE)(**scalars, **{k: a.tobytes() for k, a in arrays.items()})
    assert encode_block(WORLD_STATE, **scalars, **arrays) == expected.SerializeToString()


def test_pose_messages_are_byte_for_byte_protobufs_own():
    """Each sample's PosesInFrame equals the message built pose by pose through protobuf: random positions,
    a coordinate of exactly 0 (left out by proto3) and of -0.0 (kept), no bodies, time 0 and past a second."""
    from foxglove_schemas_protobuf.PosesInFrame_pb2 import PosesInFrame

    from museum.logs.writer import pose_messages

    rng = np.random.default_rng(3)
    xy = rng.random((6, 5, 2)).astype(np.float32) * 6
    xy[2, 1, 0] = 0.0
    xy[3, 4, 1] = -0.0
    times = [0, 100_000_000, 2_500_000_000, 7, 10**12, 123_456_789_012]
    for bodies in (xy, xy[:, :0]):
        got = pose_messages(bodies, times)
        for k, ns in enumerate(times):
            msg = PosesInFrame(frame_id="world")
            msg.timestamp.seconds, msg.timestamp.nanos = ns // 10**9, ns % 10**9
            for x, y in bodies[k].tolist():
                pose = msg.poses.add()
                pose.orientation.w = 1.0
                pose.position.x, pose.position.y = x, y
            assert got[k] == msg.SerializeToString(), k


def test_every_field_of_every_event_topic_round_trips(tmp_path, small_cfg):
    """Each decision field, each reward term, each weight change, read back in its own column: a writer that
    swaps two of them (explored and frozen, nr and wt) fails here."""
    from museum.model.kernel_data import DECISION_FIELDS, N_DECISION_FIELDS
    from museum.model.states import state_counts

    cfg = small_cfg("learn", steps=20000)
    result = run_episode(cfg, 0, record=True)
    path = tmp_path / "ep_000.mcap"
    write_episode(path, cfg, result)
    log, rows = read_episode(path), result.trace.decisions
    col = {name: rows[:, k] for k, name in enumerate(DECISION_FIELDS)}
    for name in ("explored", "frozen", "froze_prev"):  # flags that differ from each other in this episode
        assert 0 < col[name].sum() < len(rows), name
    assert (col["explored"] != col["frozen"]).any() and (col["frozen"] != col["froze_prev"]).any()
    logged = DECISION_FIELDS[: DECISION_FIELDS.index("updated_q")]  # the decision topic's own columns
    assert set(logged) <= set(log.decisions.columns)
    for name in logged:
        np.testing.assert_array_equal(log.decisions[name].to_numpy(dtype=float), col[name], err_msg=name)
    targets, robots = state_counts(col["state"].astype(np.int64), cfg.learn.max_robots_state)
    np.testing.assert_array_equal(log.decisions["state_targets"].to_numpy(), targets)
    np.testing.assert_array_equal(log.decisions["state_robots"].to_numpy(), robots)
    np.testing.assert_array_equal(np.array(log.decisions["q"].tolist()), rows[:, N_DECISION_FIELDS:])
    updates = rows[col["prev_state"] >= 0]
    ucol = {name: updates[:, k] for k, name in enumerate(DECISION_FIELDS)}
    for term in ("tt", "nr", "sc", "wt"):
        assert np.any(ucol[f"reward_{term}"] != 0), term  # each term is present, so a swap shows
        np.testing.assert_array_equal(log.rewards[term].to_numpy(), ucol[f"reward_{term}"], err_msg=term)
    np.testing.assert_array_equal(log.rewards["total"].to_numpy(), ucol["reward"])
    for name, source in (("step", "step"), ("robot", "robot"), ("state", "prev_state")):
        np.testing.assert_array_equal(log.rewards[name].to_numpy(dtype=float), ucol[source], err_msg=name)
    changes = np.flatnonzero(np.any(np.diff(log.weight, axis=0) != 0, axis=1)) + 1
    assert set(log.weights["step"]) >= set(
        changes.tolist()
    )  # every change of the full-rate weight is an event


def test_a_log_without_the_full_rate_state_holds_the_same_row_in_an_eighth_of_the_bytes(tmp_path, small_cfg):
    from museum.analysis.load import row_from_log
    from museum.logs.reader import read_events

    cfg = small_cfg("learn", steps=20000)  # the paper's episode
    result = run_episode(cfg, 0, record=True)
    full, events = tmp_path / "full" / "ep_000.mcap", tmp_path / "events" / "ep_000.mcap"
    write_episode(full, cfg, result)
    cfg.record.state = False  # record=events
    write_episode(events, cfg, result)
    # a learner's decisions and rewards are most of what is left: 12% of the bytes; an apf episode's, 3%
    assert events.stat().st_size <= 0.12 * full.stat().st_size, (events.stat().st_size, full.stat().st_size)
    with open(events, "rb") as f:
        topics = {c.topic for c in make_reader(f).get_summary().channels.values()}
    assert "/world/state" not in topics and {"/episode/summary", "/robots/decision", "/robots/pose"} <= topics
    assert read_summary(events) == read_summary(full)  # the same results, the same identity
    a, b = read_events(full), read_events(events)
    assert a.summary == b.summary and a.blocks == b.blocks  # every event block, byte for byte
    assert {k: v for k, v in row_from_log(events).items() if k not in ("path", "job")} == {
        k: v for k, v in row_from_log(full).items() if k not in ("path", "job")
    }
    with pytest.raises(LogError, match=r"without the full-rate state .* record=mcap: .* episode index \(0\)"):
        read_episode(events)
