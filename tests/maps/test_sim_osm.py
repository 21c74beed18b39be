"""The OSM path end to end on a world whose truth is known: the simulator writes its campus
as OSM XML, ``navviz map --osm`` renders it into a copy of the drive, and alignment,
instruction crops and fake turns behave as on the simulator's own map."""

from __future__ import annotations

import json
import shutil

import numpy as np
import pytest

from navviz.cli import main
from navviz.maps.roadgraph import load_road_graph
from navviz.route import frame_instruction, load_alignment
from navviz.route.instruction import InstructionRenderer
from navviz.session import Session
from navviz.session import layout as L


@pytest.fixture(scope="module")
def pair(tmp_path_factory):
    root = tmp_path_factory.mktemp("simosm")
    sim, osm = root / "sim", root / "campus.osm"
    assert main(["simulate", "--route", "demo", "--frames", "60", "--image-hw", "48", "96", "--out", str(sim),
                 "--osm-out", str(osm)]) == 0
    shutil.copytree(sim, root / "osm")
    assert main(["map", str(root / "osm"), "--osm", str(osm)]) == 0
    for folder in (sim, root / "osm"):
        assert main(["align", str(folder)]) == 0
    return Session.open(sim), Session.open(root / "osm"), osm


def test_the_osm_file_is_xml_with_the_campus(pair):
    text = pair[2].read_text()
    assert text.startswith("<?xml") and text.count('k="highway" v="residential"') == 17
    assert text.count('k="building"') > 20


def test_the_new_map_has_a_road_graph_with_the_campus_junctions(pair):
    sim, osm, _ = pair
    graph = load_road_graph(osm.folder)
    assert graph is not None and load_road_graph(sim.folder) is None
    assert len(graph.junctions) == 8  # 2 crossroads + 6 T-junctions of the 4 x 3 grid
    truth = json.loads((sim.folder / L.TRUTH_JUNCTIONS).read_text())
    d = np.linalg.norm(graph.junctions_xy_m - np.array(truth[0]["xy_m"]), axis=1)
    assert d.min() < 0.05  # the junction the drive reaches, to the centimetre


def test_the_route_stays_where_it_was_in_world_metres(pair):
    sim, osm, _ = pair
    a = sim.manifest.georef.px_to_world(sim.route.points_px)
    b = osm.manifest.georef.px_to_world(osm.route.points_px)
    np.testing.assert_allclose(a, b, atol=1e-6)
    assert osm.map_image.shape != sim.map_image.shape  # a different image, cut around the drive


def test_alignment_error_is_the_same_on_both_maps(pair):
    sim, osm, _ = pair
    qa, qb = (sim_q(s) for s in (sim, osm))
    assert qa["mean_m"] < 1.0
    assert abs(qa["mean_m"] - qb["mean_m"]) < 0.05 and abs(qa["max_m"] - qb["max_m"]) < 0.1


def sim_q(session: Session) -> dict:
    from navviz.commands.route_cmds import quality_of

    return quality_of(session, load_alignment(session.folder)[0])


def test_instruction_crops_show_the_same_roads_and_turns(pair):
    sim, osm, _ = pair
    als = [load_alignment(s.folder)[0] for s in (sim, osm)]
    rs = [InstructionRenderer.for_session(s, al.settings) for s, al in zip((sim, osm), als)]
    assert rs[0].graph_junctions is None and rs[1].graph_junctions is not None
    ious, both = [], 0
    truth = json.loads((sim.folder / L.TRUTH_JUNCTIONS).read_text())[0]
    for f in range(0, sim.num_frames, 5):
        insts = [frame_instruction(s, al, f, renderer=r) for s, al, r in zip((sim, osm), als, rs)]
        masks = [r.road_mask(i.out_from_world) for r, i in zip(rs, insts)]
        ious.append((masks[0] & masks[1]).sum() / (masks[0] | masks[1]).sum())
        ja, jb = (frame_instruction(s, al, f, fake="left", renderer=r).junction for s, al, r in zip((sim, osm), als, rs))
        if jb is not None:  # the graph junction is the true one, at the true distance ahead
            pose = sim.pose_at_frames(np.array([f]))[0]
            u = np.array([np.cos(als[1].heading_rad[f]), np.sin(als[1].heading_rad[f])])
            assert jb.distance_m == pytest.approx(float((np.array(truth["xy_m"]) - pose[:2]) @ u), abs=1.0)
            assert jb.left and not jb.right  # demo: the first junction offers left and straight
        if ja is not None and jb is not None:
            both += 1
            assert abs(ja.distance_m - jb.distance_m) < 1.5
    assert min(ious) > 0.9
    assert both >= 2


def test_a_procedural_world_keeps_its_junctions_widths_and_one_ways(tmp_path):
    from navviz.maps.geodesy import LocalFrame
    from navviz.maps.osm import read_osm
    from navviz.maps.osmmap import osm_map
    from navviz.sim.osmout import write_world_osm
    from navviz.sim.world import build_world

    world, frame = build_world(3, "proc-v1"), LocalFrame(30.2655, 120.1230)
    g = world.graph
    osm = read_osm(write_world_osm(world, tmp_path / "proc.osm.pbf", frame.to_lat_lon))
    m = osm_map(osm, frame.to_enu, np.concatenate(list(g.edges.values()))[::50], px_per_m=0.5)
    truth = np.array([g.nodes[n] for n in g.nodes if g.degree(n) >= 3])
    assert len(m.graph.junctions) == len(truth) > 10
    d = np.linalg.norm(m.graph.junctions_xy_m[:, None] - truth[None], axis=2)
    assert d.min(axis=0).max() < 0.05  # every junction of the world, to the centimetre
    widths = sorted({round(2 * g.profile(e).half_m, 3) for e in g.edges})
    assert sorted({round(e.width_m, 3) for e in m.graph.edges}) == widths and len(widths) > 1
    roads = [w for w in osm.ways if w.tags.get("highway") == "residential"]
    assert sum(w.tags.get("oneway") == "yes" for w in roads) == len(g.oneway) > 0


def test_compliance_probes_come_from_the_road_graph_without_truth(pair):
    from navviz.route.junctions import graph_probes

    sim, osm, _ = pair
    r = InstructionRenderer.for_session(osm)
    probes = graph_probes(osm.pose_at_frames()[:, [0, 1, 3]], r.graph_junctions)
    truth = json.loads((sim.folder / L.TRUTH_JUNCTIONS).read_text())
    assert [sorted(p["options"]) for p in probes] == [sorted(t["options"]) for t in truth]
    # the truth counts 12 m along the lane, the graph probe 12 m straight ahead: a frame or so apart
    assert all(abs(p["frame"] - t["frame"]) <= 2 for p, t in zip(probes, truth))
