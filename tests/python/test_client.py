"""The Python client against a running posetreed: every answer equals what the `posetree` CLI
prints with --json for the same request; failures raise with the daemon's status and message."""
import json
import os
import subprocess
import sys
import time

import numpy as np
import pytest

import posetree


def cli(tools, endpoint, *args, check=True):
    """`posetree ARGS --json --connect ENDPOINT`, parsed (or the finished process)."""
    run = subprocess.run([tools["POSETREE_CLI"], *args, "--json", "--connect", endpoint],
                         capture_output=True, text=True)
    if not check:
        return run
    assert run.returncode == 0, run.stderr
    return json.loads(run.stdout)


@pytest.fixture
def client(endpoint):
    with posetree.Client(endpoint, timeout_ms=5000) as c:
        yield c


def test_info(tools, endpoint, client):
    info, expected = client.info(), cli(tools, endpoint, "info")
    assert info["frame_count"] == expected["frames"]
    assert info["exemplar_count"] == expected["exemplars"]
    assert info["fps"] == expected["fps"]
    assert info["window_frames"] == expected["window_frames"]
    assert info["build_id"] == expected["build_id"]
    assert info["limits"] == expected["limits"]
    assert [(c["name"], c["frame_count"]) for c in info["clips"]] == \
        [(c["name"], c["frames"]) for c in expected["clips"]]


def test_tree(tools, endpoint, client):
    tree, expected = client.tree(), cli(tools, endpoint, "tree")
    assert tree["root"] == expected["root"] and tree["node_count"] == expected["nodes"]
    assert tree["edges"].tolist() == expected["edges"]
    names = [client.clip_name(int(c)) for c in tree["leaf_exemplars"]["clip"]]
    assert list(zip(names, tree["leaf_exemplars"]["frame"].tolist())) == \
        [(e["clip"], e["frame"]) for e in expected["leaf_exemplars"]]
    assert np.array_equal(tree["layout"], np.array(expected["layout"], dtype=np.float32))
    assert tree["parent"][tree["root"]] == -1


def test_center_view(tools, endpoint, client):
    counts, furthest = client.center_view(2)
    expected = cli(tools, endpoint, "center", "2")
    assert counts.dtype == np.uint16
    assert counts.tolist() == expected["edge_counts"]
    assert furthest == len(expected["ring_sizes"]) - 1


def test_region(tools, endpoint, client):
    leaves = list(range(0, 60, 2))
    region = client.region(leaves, min_length=2, limit=5)
    expected = cli(tools, endpoint, "region", *map(str, leaves), "--min-length", "2", "--limit",
                   "5")
    assert region.total_segments == expected["total_segments"]
    assert region.total_frames == expected["total_frames"]
    assert region.exemplars.tolist() == expected["exemplars"]
    got = [(client.clip_name(int(s["clip"])), int(s["start"]), int(s["end"]), int(s["centre"]))
           for s in region.segments]
    assert got == [(s["clip"], s["start"], s["end"], s["centre"]) for s in expected["segments"]]
    assert len(got) == 5 < region.total_segments


def test_every_level_of_a_hierarchy_equals_the_cli(tools, levels_endpoint):
    with posetree.Client(levels_endpoint, timeout_ms=5000) as c:
        top = c.tree()
        assert top["leaf_level"] >= 1 and top["leaf_frames"].sum() == c.info()["frame_count"]
        level, node = top["leaf_level"], int(top["leaf_nodes"][0])
        group = c.tree(tree=(level, node))
        expected = cli(tools, levels_endpoint, "tree", "--level", str(level), "--node", str(node))
        assert group["leaf_level"] == level - 1 == expected["leaf_level"]
        assert group["leaf_nodes"].tolist() == expected["leaf_nodes"]
        assert group["edges"].tolist() == expected["edges"]
        counts, _ = c.center_view(0, tree=(level, node))
        assert counts.tolist() == cli(tools, levels_endpoint, "center", "0", "--level", str(level),
                                      "--node", str(node))["edge_counts"]
        # A top leaf's region is every frame below it, as its group's whole tree is.
        below = c.region([0]).total_frames
        assert below == top["leaf_frames"][0]
        assert c.region([group["root"]], tree=(level, node)).total_frames == below
        with pytest.raises(posetree.PosetreeError) as refused:
            c.tree(tree=(level + 5, 0))
        assert refused.value.status_name == "OutOfRange"


@pytest.mark.parametrize("extra", [[], ["--min-gap", "10"], ["--exact"]])
def test_knn_frame(tools, endpoint, client, extra):
    name = client.info()["clips"][2]["name"]
    knn = client.knn(frame=(name, 40), k=7, min_gap=10 if "--min-gap" in extra else -1,
                     exact="--exact" in extra)
    expected = cli(tools, endpoint, "knn", "--clip", name, "--frame", "40", "-k", "7", *extra)
    assert knn.candidates == expected["candidates"]
    assert [(client.clip_name(int(c)), int(f)) for c, f in zip(knn.clips, knn.frames)] == \
        [(m["clip"], m["frame"]) for m in expected["matches"]]
    assert np.array_equal(knn.distances,
                          np.array([m["distance"] for m in expected["matches"]], np.float32))
    assert (knn.clips[0], knn.frames[0]) == (2, 40)
    assert knn.query_code.shape == (128,)


def test_knn_code_window_and_scopes(tools, endpoint, client):
    by_frame = client.knn(frame=(2, 40), k=5)
    by_code = client.knn(code=by_frame.query_code, k=5)
    assert by_code.frames.tolist() == by_frame.frames.tolist()
    window_frames = client.info()["window_frames"]
    window, _ = client.clip(2, start=40 - window_frames // 2, count=window_frames)
    by_window = client.knn(window=window, k=3, motions=[(0, 5), (2, 40), (2, 9)], min_gap=0)
    assert sorted(by_window.frames.tolist()) == [5, 9, 40]
    root = client.tree()["root"]
    in_region = client.knn(frame=(2, 40), k=5, region=[root])
    assert in_region.frames.tolist() == by_frame.frames.tolist()


def test_filters_pass_through_as_the_clis(tools, endpoint, client):
    name = client.info()["clips"][2]["name"]
    # Clip 2's frames 0..59 (the query's own among them) and clip 0's first 20 are left out.
    knn = client.knn(frame=(name, 40), k=6, exclude_ranges=[(name, 0, 60), (0, 0, 20)])
    expected = cli(tools, endpoint, "knn", "--clip", name, "--frame", "40", "-k", "6",
                   "--exclude", name + ":0-60", "--exclude", "0:0-20")
    assert [(client.clip_name(int(c)), int(f)) for c, f in zip(knn.clips, knn.frames)] == \
        [(m["clip"], m["frame"]) for m in expected["matches"]]
    assert knn.candidates == client.info()["frame_count"] - 80 == expected["candidates"]
    assert not any(c == 2 and f < 60 for c, f in zip(knn.clips, knn.frames))
    root = client.tree()["root"]
    region = client.region([root], exclude_ranges=[(name, 0, 60)])
    assert region.total_frames == client.info()["frame_count"] - 60
    rc = client.recluster(motions=[(0, 5), (0, 50), (2, 20), (2, 300)],
                          exclude_ranges=[(name, 0, 60)])
    assert rc.motions.tolist() == [(0, 5), (0, 50), (2, 300)]
    # The tiny index has no tags: naming one is refused with the field.
    with pytest.raises(posetree.PosetreeError) as refused:
        client.knn(frame=(name, 40), include_tags=["walk"])
    assert refused.value.status_name == "InvalidArgument"
    assert "filter.include_tags[0] = 'walk'" in refused.value.message
    run = cli(tools, endpoint, "knn", "--clip", name, "--frame", "40", "--tag", "walk",
              check=False)
    assert run.returncode == 1 and "filter.include_tags[0] = 'walk'" in run.stderr
    assert client.info()["tags"] == [] and client.info()["clips"][0]["tags"] == []


def test_motion_file_window_matches_the_cli(tools, endpoint, client):
    # A take the tiny index does not hold.
    path = os.path.join(tools["POSETREE_SOURCE_DIR"], "data/cmu/bvh-daz/05_01.bvh")
    expected = cli(tools, endpoint, "knn", "--file", path, "--frame", "20", "-k", "4")
    sys.path.insert(0, os.path.join(tools["POSETREE_SOURCE_DIR"], "python/examples"))
    import find_takes
    poses = find_takes.import_poses(tools["POSETREE_BUILD_CLI"], path)
    window = find_takes.window_at(poses, 20, client.info()["window_frames"])
    knn = client.knn(window=window, k=4)
    assert [(client.clip_name(int(c)), int(f)) for c, f in zip(knn.clips, knn.frames)] == \
        [(m["clip"], m["frame"]) for m in expected["matches"]]


def test_poses_and_clip(tools, endpoint, client):
    name = client.info()["clips"][0]["name"]
    poses = client.poses([(name, 3), (1, 7)])
    assert poses.shape == (2, 16, 3) and poses.dtype == np.float32
    expected = cli(tools, endpoint, "poses", name + ":3", "1:7")
    assert np.array_equal(poses[0, 3], np.array(expected[0]["joints"]["head"], np.float32))
    assert np.array_equal(poses[1, 0], np.array(expected[1]["joints"]["root"], np.float32))
    positions, fps = client.clip(name, start=5, count=10)
    expected = cli(tools, endpoint, "clip", name, "--start", "5", "--count", "10")
    assert positions.shape == (10, 16, 3) and fps == expected["fps"]
    assert np.array_equal(positions.ravel(), np.array(expected["positions"], np.float32))


def test_recluster(tools, endpoint, client):
    motions = [(0, 5), (0, 50), (1, 10), (1, 30), (2, 20), (2, 300)]
    rc = client.recluster(motions=motions, damping=0.6)
    expected = cli(tools, endpoint, "recluster", "--damping", "0.6", "--motions",
                   *["%d:%d" % m for m in motions])
    assert rc.iterations == expected["iterations"] and rc.converged == expected["converged"]
    assert len(rc.exemplars) == len(expected["clusters"])
    got = [(client.clip_name(int(rc.motions[e]["clip"])), int(rc.motions[e]["frame"]))
           for e in rc.exemplars]
    assert got == [(c["exemplar"]["clip"], c["exemplar"]["frame"]) for c in expected["clusters"]]
    assert rc.labels.shape == (6,)


def test_refusals_carry_the_daemons_status_and_message(tools, endpoint, client):
    with pytest.raises(posetree.PosetreeError) as refused:
        client.center_view(-5)
    assert refused.value.status == 4 and refused.value.status_name == "OutOfRange"
    # Global options before the command here: after "--" everything is the exemplar.
    run = subprocess.run([tools["POSETREE_CLI"], "--connect", endpoint, "center", "--", "-5"],
                         capture_output=True, text=True)
    assert run.returncode == 1, run.stderr
    assert refused.value.message in run.stderr
    with pytest.raises(posetree.PosetreeError) as refused:
        client.knn(frame=(0, 0), k=0)
    assert refused.value.status == 5  # InvalidArgument
    with pytest.raises(posetree.PosetreeError):
        client.knn(frame=("no-such-clip", 0))


def test_timeout_raises_within_its_time():
    # Nothing listens on this endpoint: the send cannot even queue (ZMQ_IMMEDIATE).
    start = time.monotonic()
    with posetree.Client("tcp://127.0.0.1:9", timeout_ms=300) as c:
        with pytest.raises(posetree.PosetreeTimeout) as timed_out:
            c.info()
    assert timed_out.value.status is None
    assert isinstance(timed_out.value, TimeoutError)
    assert time.monotonic() - start < 3


def test_find_takes_example(tools, endpoint):
    path = os.path.join(tools["POSETREE_SOURCE_DIR"], "data/cmu/bvh-daz/07_01.bvh")
    run = subprocess.run([sys.executable,
                          os.path.join(tools["POSETREE_SOURCE_DIR"], "python/examples/find_takes.py"),
                          path, "--connect", endpoint, "--posetree-build",
                          tools["POSETREE_BUILD_CLI"], "--json"],
                         capture_output=True, text=True, env=os.environ)
    assert run.returncode == 0, run.stderr
    takes = json.loads(run.stdout)["takes"]
    assert takes[0]["clip"] == "07_01"  # a take in the index finds itself first
    assert takes[0]["share"] > 0.5


def test_curve_keys_from_keygen_answer_and_others_time_out(tools, tmp_path):
    """posetree keygen's files: the listed client key is answered (and the CLI with the same
    files agrees), an unlisted key and a plain client time out, a bad file names its line."""
    from conftest import serve
    for name in ("server", "alice", "bob"):
        subprocess.run([tools["POSETREE_CLI"], "keygen", "--out", str(tmp_path / name)],
                       check=True, capture_output=True)
    authorized = tmp_path / "authorized"
    authorized.write_text((tmp_path / "alice.pub").read_text())
    server_pub = str(tmp_path / "server.pub")
    for endpoint in serve(tools, tools["POSETREE_TEST_INDEX"],
                          ("--curve-server-key", str(tmp_path / "server.key"),
                           "--authorized-keys", str(authorized))):
        with posetree.Client(endpoint, timeout_ms=3000, curve_server_public=server_pub,
                             curve_key=str(tmp_path / "alice.key")) as alice:
            info = alice.info()
            assert info["frame_count"] > 0
        cli = subprocess.run([tools["POSETREE_CLI"], "--connect", endpoint, "--json",
                              "--curve-server-public", server_pub,
                              "--curve-key", str(tmp_path / "alice.key"), "info"],
                             check=True, capture_output=True, text=True)
        assert json.loads(cli.stdout)["frames"] == info["frame_count"]
        for keys in ({"curve_server_public": server_pub,
                      "curve_key": str(tmp_path / "bob.key")}, {}):
            with posetree.Client(endpoint, timeout_ms=500, **keys) as other:
                with pytest.raises(posetree.PosetreeTimeout):
                    other.info()
    (tmp_path / "bad.key").write_text('public-key = "short"\n')
    with pytest.raises(ValueError, match=r"bad.key:1: public-key is not a 40-character Z85 key"):
        posetree.Client("tcp://127.0.0.1:1", curve_server_public=server_pub,
                        curve_key=str(tmp_path / "bad.key"))
