"""Live streaming of a recording (`EpisodeRecorder(live_url=...)`) against a real `rerun` server:
what the server receives is what the file holds; a file-only recorder never touches the network;
URLs are checked by Rerun's own parser and for a listener before an episode starts."""

import time

import numpy as np
import pytest
import rerun as rr

from picksim.scenes import generators
from picksim.sim.episode.hold_episode import run_hold
from picksim.sim.errors import InputError
from picksim.sim.recording import recording
from picksim.sim.recording.recording import (
    DEFAULT_VIEWER_URL,
    EpisodeRecorder,
    check_reachable,
    stream_url,
    viewer_url,
)
from picksim.sim.world import build_world
from tests.sim.recording.rerun_server import RerunServer, free_port, read, same_data


@pytest.fixture
def server(tmp_path):
    srv = RerunServer(tmp_path / "received.rrd", tmp_path / "server.log")
    yield srv
    srv.stop()


@pytest.fixture(scope="module")
def world(robot):
    return build_world(generators.generate("shelf", 1), robot)


def test_default_url_is_rerun_default():
    assert rr.GrpcSink(DEFAULT_VIEWER_URL) == rr.GrpcSink()
    assert viewer_url(9876) == DEFAULT_VIEWER_URL


@pytest.mark.parametrize(
    "url, needle",
    [
        ("garbage", "scheme"),
        ("http://127.0.0.1:9876/proxy", "scheme"),
        ("rerun+http://127.0.0.1:99999/proxy", "port"),
        ("rerun+http://127.0.0.1:9876/nope", "nope"),
    ],
)
def test_malformed_urls_are_one_line_errors(url, needle):
    with pytest.raises(ValueError) as exc:
        stream_url(url)
    assert needle in str(exc.value) and len(str(exc.value).splitlines()) == 1


def test_good_urls_pass():
    for url in (DEFAULT_VIEWER_URL, "rerun+http://localhost:1234/proxy", "rerun://host:1/proxy"):
        assert stream_url(url) == url


def test_nothing_listening_is_a_quick_one_line_input_error():
    url = viewer_url(free_port())
    t0 = time.perf_counter()
    with pytest.raises(InputError) as exc:
        check_reachable(url)
    assert time.perf_counter() - t0 < 2.0
    assert url in str(exc.value) and len(str(exc.value).splitlines()) == 1


def test_file_only_recorder_never_touches_the_network(world, tmp_path, monkeypatch):
    def forbidden(*args, **kwargs):
        raise AssertionError("a file-only recording must not stream")

    for name in ("GrpcSink", "set_sinks", "spawn", "connect_grpc"):
        monkeypatch.setattr(rr, name, forbidden)
    monkeypatch.setattr(recording.socket, "create_connection", forbidden)
    rec = EpisodeRecorder(world, tmp_path / "episode.rrd")
    try:
        run_hold(world, 0.2, rec)
    finally:
        rec.close()
    assert read(tmp_path / "episode.rrd").times("robot/wrist_3_link").max() >= 0.15


def test_live_recorder_sends_the_server_what_it_writes(world, server, tmp_path):
    rec = EpisodeRecorder(world, tmp_path / "episode.rrd", live_url=server.url)
    try:
        run_hold(world, 0.5, rec)
    finally:
        rec.close()
    server.stop()
    assert rec.live_error is None
    mine, got = read(tmp_path / "episode.rrd"), read(server.save)
    assert len(got.times("robot/wrist_3_link")) == len(mine.times("robot/wrist_3_link")) >= 15
    assert got.static("robot/upper_arm_link/upper_arm_link_0", "Mesh3D:vertex_positions")
    assert got.static("world/tcp/trace", "LineStrips3D:strips")
    assert same_data(mine, got) == []


def test_stream_only_recorder_writes_no_file(world, server, tmp_path):
    rec = EpisodeRecorder(world, None, live_url=server.url)
    try:
        run_hold(world, 0.2, rec)
    finally:
        rec.close()
    server.stop()
    assert list(tmp_path.glob("*.rrd")) == [server.save]
    assert any("holding" in t for t in read(server.save).texts())


def test_recorder_needs_a_file_or_a_stream(world):
    with pytest.raises(ValueError):
        EpisodeRecorder(world, None)


def test_stage_names_with_spaces_become_valid_entity_paths(world, tmp_path):
    """A stage such as "drop from home" names its plot and its planned path; Rerun wants no
    whitespace in an entity path (it warned and escaped it): the spaces become "_"."""
    rec = EpisodeRecorder(world, tmp_path / "episode.rrd")
    try:
        rec.scalar(0.1, "plots/planning_s/drop from home", 0.25)
        rec.planned_path(0.1, "home with the fruit", np.zeros((2, 3)))
    finally:
        rec.close()
    paths = set(read(tmp_path / "episode.rrd").entities)
    assert "/plots/planning_s/drop_from_home" in paths
    assert "/world/plans/001_home_with_the_fruit" in paths
    assert not any(" " in p or "\\" in p for p in paths)
