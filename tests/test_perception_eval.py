"""`relafford eval perception`'s measures, and the geometric (ground-truth-free) segmenter."""

import numpy as np
import pytest
from pydrake.math import RotationMatrix

from relafford_drake.bench import perception
from relafford_drake.bench.perception import (
    CorruptedSegmenter,
    _key,
    box_rotation_error_deg,
    evaluate_scene,
    format_table,
    iou,
    summarize,
)
from relafford_drake.bench.registration import format_registration_table, summarize_registration
from relafford_drake.cli import main
from relafford_drake.perception.geometric_segmentation import (
    GeometricSegmenter,
    decompose,
    role_of,
)
from relafford_drake.perception.segmentation import LabelImageSegmenter


def test_box_rotation_error_ignores_axis_labelling_not_turns():
    R = RotationMatrix.MakeZRotation(0.3).matrix()
    quarter = R @ RotationMatrix.MakeZRotation(np.pi / 2).matrix()
    assert box_rotation_error_deg(R, quarter) == pytest.approx(0.0, abs=1e-6)
    turned = R @ RotationMatrix.MakeZRotation(np.radians(10)).matrix()
    assert box_rotation_error_deg(R, turned) == pytest.approx(10.0, abs=1e-6)


def test_corrupted_masks():
    label = np.zeros((40, 40), np.int16)
    label[10:30, 10:30] = 1
    label[0:5, 0:5] = 2
    base = LabelImageSegmenter({"door": (1,), "body": (2,)})
    rng = np.random.default_rng(0)
    full = base.mask("door", None, label)
    eroded = CorruptedSegmenter(base, "erode", rng).mask("door", None, label)
    dilated = CorruptedSegmenter(base, "dilate", rng).mask("door", None, label)
    assert eroded.sum() < full.sum() < dilated.sum()
    assert (eroded <= full).all() and (full <= dilated).all()
    missed = CorruptedSegmenter(base, "missed_part", rng, missed="door")
    assert not missed.mask("door", None, label).any()
    assert missed.mask("body", None, label).sum() == 25
    assert iou(full, eroded) == pytest.approx(eroded.sum() / full.sum())


def test_parts_are_named_by_role():
    assert role_of("door handle") == "handle"
    assert role_of("drawer") == "panel" and role_of("sliding window") == "pane"
    assert role_of("seat lid") == "lid" and role_of("screen") == "lid"
    assert role_of("microwave body") == "body" and role_of("table top") == "body"


@pytest.fixture(scope="module")
def microwave_rows():
    return evaluate_scene("microwave", 0, "label", ("clean", "depth_noise", "missed_part"))


def test_noisy_depth_costs_the_oracle_little(microwave_rows):
    clean, noisy, missed = microwave_rows
    assert clean["registered"] and clean["primary_translation_cm"] == 0.0
    assert noisy["registered"]
    assert noisy["primary_translation_cm"] < 1.0 and noisy["anchor_translation_cm"] < 1.5
    assert noisy["axis_error_deg"] < 3.0 and noisy["axis_distance_cm"] < 1.5
    assert noisy["primary_tracker_hz"] > 0


def test_a_missed_part_is_a_named_failure_not_a_pose(microwave_rows):
    missed = microwave_rows[2]
    assert not missed["registered"]
    assert missed["failure"].startswith("PerceptionError")
    assert "axis_error_deg" not in missed


@pytest.fixture(scope="module")
def scene_rows():
    return evaluate_scene("microwave", 0, "label", ("clean", "occlusion", "clutter"))


def test_the_occlusion_condition_hides_30_percent_of_the_task_part(scene_rows):
    clean, occluded, _ = scene_rows
    assert occluded["condition"] == "occlusion"
    # The object stands where it stands in the clean scene: the poses compare directly.
    assert occluded["placement_identical"]
    assert occluded["occluded_fraction"] == pytest.approx(0.3, abs=0.04)
    # The oracle's mask is the visible part (IoU 1 against itself), and that is the
    # unoccluded part less what the panel hides.
    assert occluded["primary_iou"] == 1.0
    assert occluded["primary_iou_unoccluded"] < 0.8
    assert occluded["primary_iou_unoccluded"] == pytest.approx(
        1.0 - occluded["occluded_fraction"], abs=0.05
    )
    assert clean["primary_iou"] == 1.0 and "occluded_fraction" not in clean
    assert occluded["registered"] and occluded["primary_translation_cm"] > 0.0
    assert occluded["axis_error_deg"] < 5.0


def test_the_clutter_condition_puts_distractors_in_the_picture(scene_rows):
    clutter = scene_rows[2]
    assert clutter["condition"] == "clutter" and clutter["placement_identical"]
    assert clutter["distractors_placed"] == 3
    assert 1 <= clutter["distractors_visible"] <= 3
    assert clutter["registered"] and clutter["axis_error_deg"] < 5.0


def test_scene_conditions_have_their_own_keys_and_table_entries(scene_rows):
    assert len({_key(r) for r in scene_rows}) == 3
    table = format_table(summarize(scene_rows))
    assert "occlusion" in table and "hid 0.3" in table and "/3.00 seen" in table


def test_a_scene_condition_renders_its_station_only_when_asked(monkeypatch):
    built = []
    first_frame = perception._first_frame
    monkeypatch.setattr(perception, "_first_frame", lambda s: built.append(s) or first_frame(s))
    (row,) = evaluate_scene("microwave", 0, "label", ("clean",))
    assert row["registered"] and len(built) == 1
    assert built[0].occlusion == 0.0 and built[0].distractors == 0


def test_geometric_segmenter_finds_the_door_without_labels():
    from relafford_drake.scenes.scenario import load_scenario
    from relafford_drake.scenes.station import make_station

    station = make_station(load_scenario("microwave_noisy_geometric", seed=0))
    context = station.diagram.CreateDefaultContext()

    def image(kind):
        port = station.diagram.GetOutputPort(f"static_camera.{kind}")
        return np.array(port.Eval(context).data)

    rgb, depth = image("color_image"), image("depth_image_32f")[..., 0]
    label = image("label_image")[..., 0]
    calib = station.calibrations["static_camera"]
    seg = GeometricSegmenter()
    frame = {"depth": depth, "K": calib.intrinsics(), "X_WC": calib.X_PC}
    door = seg.mask("door", rgb, None, **frame)
    oracle = LabelImageSegmenter(station.part_labels)
    assert iou(door, oracle.mask("door", None, label)) > 0.7
    with pytest.raises(ValueError, match="depth"):
        seg.mask("door", rgb, None)
    # The whole graph from those masks, on the noisy frame: the body stands on the counter
    # (the unmasked rim of its top between the segmenter's regions is no support), and the
    # hinge is the door's far vertical edge.
    from relafford_drake.evaluation import axis_errors
    from relafford_drake.knowledge.grounding import ground_topology
    from relafford_drake.perception.relational import build_relational_graph
    from relafford_drake.systems.topology_source import TopologySource

    instruction = "open the microwave door"
    topology = ground_topology(TopologySource(instruction).topology, instruction, oracle.resolve)
    graph = build_relational_graph(topology, seg, rgb, depth, None, calib.intrinsics(), calib.X_PC)
    assert graph.anchor.box.extents[2] > 0.2
    gt = station.ground_truth
    angle, dist = axis_errors(graph, gt.object.joint, gt.root_pose(context))
    assert angle < 3.0 and dist < 3.0


def _counter_scene(slab_lo, slab_hi):
    """A counter in view (its top at the image centre) and on it a slab (a closed laptop)."""
    from synthetic_rgbd import Box, calibration, render

    calib = calibration()
    boxes = [
        Box(np.array([-2.0, -2.0, -0.05]), np.array([3.0, 2.0, 0.0]), 3),
        Box(np.array([0.55, -0.3, 0.0]), np.array([1.0, 0.3, 0.14]), 4),
        Box(np.asarray(slab_lo, float), np.asarray(slab_hi, float), 5),
    ]
    depth, label = render(boxes, calib)
    color = np.full(depth.shape + (4,), 128, np.uint8)
    return decompose(color, depth, calib.intrinsics(), calib.X_PC), label == 5


def test_a_support_is_found_by_what_it_carries():
    # The image centre falls on the counter's top, and the slab on it (2.5 cm thick, its sides
    # seen edge-on) is joined to it in 3D: the counter is the support (it carries a region
    # inside its outline), and the object is what it carries, not the counter.
    dec, slab = _counter_scene([0.72, 0.02, 0.14], [0.92, 0.26, 0.165])
    obj = dec.mask("object")
    assert (obj & slab).sum() > 0.95 * obj.sum()  # none of the counter
    assert (obj & slab).sum() > 0.5 * slab.sum()  # the slab's top (its rim is boundary)


@pytest.fixture(scope="module")
def registration_rows():
    return evaluate_scene("microwave", 0, "label", ("clean", "model_based", "model_free"))


def test_a_known_mesh_is_registered_without_a_guess_and_no_wrong_pose_is_accepted(
    registration_rows,
):
    row = registration_rows[1]
    assert row["condition"] == "model_based"
    assert row["primary_mb_ok"] and row["primary_mb_correct"]
    assert row["primary_mb_translation_cm"] < 1.0 and row["primary_mb_rotation_deg"] < 5.0
    for part in ("primary", "anchor"):
        ok, correct = row[f"{part}_mb_ok"], row[f"{part}_mb_correct"]
        assert row[f"{part}_mb_false_accept"] == (ok and not correct)
        assert ok or row[f"{part}_mb_failure"]


def test_fused_models_follow_a_moved_and_knocked_object(registration_rows):
    row = registration_rows[2]
    assert row["condition"] == "model_free" and row["knocked"] and row["wrist_views"] >= 1
    # The handle moved ~11 cm (the door's step and the knock): beyond the ICP's reach from
    # its last pose, the global estimate finds it again; the first-frame template does not.
    assert row["primary_true_motion_cm"] > 5.0
    for model in ("static", "wrist"):
        assert row[f"primary_{model}_ok"] and row[f"primary_{model}_translation_cm"] < 1.0
        assert row[f"anchor_{model}_ok"] and row[f"anchor_{model}_translation_cm"] < 1.5
    assert row["primary_template_translation_cm"] > 5.0
    table = format_registration_table(summarize_registration(registration_rows))
    assert "model_based" in table and "wrist" in table and "template" in table


def test_eval_perception_refuses_bad_arguments_in_one_line(capsys):
    assert main(["eval", "perception", "--scenes", "0"]) == 2
    assert main(["eval", "perception", "--corruption", "fog"]) == 2
    assert main(["eval", "perception", "--distractors", "-1"]) == 2
    assert main(["eval", "perception", "--object", "/no/such/folder"]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 4 and "fog" in err[1] and "distractors" in err[2]
    assert "/no/such/folder" in err[3]


def _decomposed(boxes, calib=None):
    from synthetic_rgbd import calibration, render

    calib = calib or calibration()
    depth, label = render(boxes, calib)
    color = np.full(depth.shape + (4,), 128, np.uint8)
    return decompose(color, depth, calib.intrinsics(), calib.X_PC), label


FLOOR = ([-2.0, -2.0, -0.05], [3.0, 2.0, 0.0], 3)


def test_what_runs_out_of_the_image_is_background_not_the_object():
    # A wall behind the object runs out of view on both sides: larger and as central as the
    # object, it is still background (the normals' stencil frames the image in boundary
    # pixels, so "touching the border" means reaching that frame).
    from synthetic_rgbd import Box

    floor, wall = (
        Box(*map(np.asarray, FLOOR[:2]), 3),
        Box(np.array([1.1, -3, 0]), np.array([1.2, 3, 2]), 7),
    )
    body = Box(np.array([0.60, -0.12, 0.0]), np.array([0.80, 0.12, 0.2]), 4)
    dec, label = _decomposed([floor, wall, body])
    obj = dec.mask("object")
    assert not (obj & (label == 7)).any()
    assert (obj & (label == 4)).sum() > 0.5 * (label == 4).sum()


def test_a_plane_seen_at_a_grazing_angle_is_no_depth_step():
    # A low camera sees the floor at a few degrees: centimetres of depth from one pixel to the
    # next, but no step (its inverse depth is affine in the pixels); the box's occluding rim is.
    import math

    import cv2
    from synthetic_rgbd import Box, render

    from relafford_drake.perception.geometric_segmentation import depth_steps_of

    try:
        from relafford_drake.sensors import CameraCalibration, look_at
    except ImportError:
        from relafford_drake.scenes.cameras import CameraCalibration, look_at
    f = 0.5 * 240 / math.tan(math.radians(25))
    X_WC = look_at([0.0, 0.0, 0.25], [1.5, 0.0, 0.0])
    calib = CameraCalibration(width=320, height=240, fx=f, fy=f, cx=160, cy=120, X_PC=X_WC)
    floor = Box(*map(np.asarray, FLOOR[:2]), 3)
    box = Box(np.array([0.9, -0.1, 0.0]), np.array([1.1, 0.1, 0.15]), 4)
    depth, label = render([floor, box], calib)
    valid = np.isfinite(depth)
    steps = depth_steps_of(np.where(valid, depth, 10.0), valid, 0.008, 0.015)
    inside = cv2.erode((label == 3).astype(np.uint8), np.ones((5, 5), np.uint8)) > 0
    rim = (label == 4) & ~(cv2.erode((label == 4).astype(np.uint8), np.ones((3, 3), np.uint8)) > 0)
    assert inside.sum() > 10000 and (steps & inside).sum() < 0.01 * inside.sum()
    assert (steps & rim).sum() > 0.5 * rim.sum()


def test_a_thin_slab_seen_from_above_is_a_lid_on_its_support():
    # A closed laptop on the table shows little but its top face: the lid's band is measured
    # from the support under it (the table), not from its own visible points (its face alone).
    from synthetic_rgbd import Box

    floor = Box(*map(np.asarray, FLOOR[:2]), 3)
    slab = Box(np.array([0.62, -0.15, 0.0]), np.array([0.92, 0.12, 0.03]), 5)
    dec, label = _decomposed([floor, slab])
    lid = dec.mask("lid")
    assert (lid & (label == 5)).sum() > 0.5 * (label == 5).sum()
    assert (lid & (label == 5)).sum() > 0.95 * lid.sum()


def test_an_empty_view_decomposes_into_nothing():
    from synthetic_rgbd import Box

    dec, _ = _decomposed([Box(*map(np.asarray, FLOOR[:2]), 3)])
    assert not dec.mask("object").any() and not dec.mask("lid").any()


def _partnet_dir(tmp_path, cats):
    """Folders that look like PartNet-Mobility's (a mobility.urdf, a meta.json) and a README
    table naming their instructions, in a given order."""
    lines = ["| id | category | task link | joint | instruction |", "|---|---|---|---|---|"]
    for i, (name, cat) in enumerate(cats):
        folder = tmp_path / name
        folder.mkdir()
        (folder / "mobility.urdf").write_text("<robot/>")
        (folder / "meta.json").write_text(f'{{"model_cat": "{cat}"}}')
        lines.append(f"| {name} | {cat} | link_0 | revolute | open the thing {i} |")
    (tmp_path / "notes").mkdir()  # no mobility.urdf: not an object
    (tmp_path / "README.md").write_text("\n".join(lines))
    return tmp_path


def test_objects_are_taken_in_readme_order_and_instructed_from_k(tmp_path):
    from relafford_drake.bench.perception import (
        object_instruction,
        partnet_folders,
        readme_instructions,
    )
    from relafford_drake.knowledge import resolve_topology

    root = _partnet_dir(tmp_path, [("7", "Microwave"), ("20", "Table"), ("3", "NoSuchThing")])
    assert [f.name for f in partnet_folders(root)] == ["7", "20", "3"]  # not by name
    assert [f.name for f in partnet_folders(root, ["3", "7"])] == ["3", "7"]
    table = readme_instructions(root)
    text, source = object_instruction(root / "7", table)
    t = resolve_topology(text)[0]
    assert source == "kb" and (t.category, t.primary, t.anchor) == (
        "microwave",
        "door handle",
        "microwave body",
    )
    text, source = object_instruction(root / "20", table)
    assert source == "kb" and resolve_topology(text)[0].primary == "drawer handle"
    # K has no such category: the README's instruction.
    assert object_instruction(root / "3", table) == ("open the thing 2", "readme")
    with pytest.raises(perception.ScenarioError, match="no PartNet"):
        partnet_folders(root, ["99"])


def test_the_per_object_table_has_a_row_per_object_and_medians():
    from relafford_drake.bench.perception import format_object_table, object_rows

    def row(obj, cond, **kw):
        return {"category": f"/x/{obj}", "seed": 0, "condition": cond, "object": obj, **kw}

    rows = [
        row("1", "clean", axis_error_deg=0.5, axis_distance_cm=1.0),
        row(
            "1",
            "depth_noise",
            registered=True,
            primary_iou=0.9,
            anchor_iou=0.7,
            axis_error_deg=1.0,
            axis_distance_cm=2.0,
            primary_fallback="door",
        ),
        row("2", "clean", axis_error_deg=0.1, axis_distance_cm=0.2),
        row(
            "2",
            "depth_noise",
            registered=False,
            primary_iou=0.1,
            anchor_iou=0.5,
            failure="PerceptionError: part 'lid' not found",
        ),
        row(
            "3",
            "depth_noise",
            registered=True,
            primary_iou=0.5,
            anchor_iou=0.9,
            axis_error_deg=3.0,
            axis_distance_cm=None,
        ),
    ]
    per = object_rows(rows, "depth_noise")
    assert [o["object"] for o in per] == ["1", "2", "3"]
    assert per[0]["oracle_axis_error_deg"] == 0.5 and per[2]["oracle_axis_error_deg"] is None
    text = format_object_table(per, "geometric", "depth_noise")
    median = text.splitlines()[-1].split()
    # IoU over all three objects; the axis over the two found.
    assert median[:5] == ["median", "2/3", "found", "0.50", "0.70"]
    assert "2.00" in median  # the axis angle median of 1.0 and 3.0
    assert "primary = door" in text and "not found" in text


def test_a_handle_not_found_falls_back_to_its_panel(monkeypatch):
    # A segmenter that finds no handle: the graph is built on the door panel instead, and the
    # row says so (a real door carries its handle in its own mesh).
    from relafford_drake.perception import segmentation

    class NoHandle(LabelImageSegmenter):
        def mask(self, part, color, label, **frame):
            m = super().mask(part, color, label, **frame)
            return np.zeros_like(m) if part.endswith("handle") else m

    monkeypatch.setattr(segmentation, "make_segmenter", lambda name, labels: NoHandle(labels))
    clean, noisy = evaluate_scene("microwave", 0, "nohandle", ("clean", "depth_noise"))
    assert clean.get("primary_fallback") is None
    assert noisy["primary_fallback"] == "door" and noisy["registered"]


def test_an_object_too_large_for_the_view_is_still_the_object():
    # A cabinet running out of the image: its regions that reach the border start no object,
    # but they join the one its drawer front (inside the view) starts.
    from synthetic_rgbd import Box

    floor = Box(*map(np.asarray, FLOOR[:2]), 3)
    cabinet = Box(np.array([0.60, -2.0, 0.0]), np.array([0.95, 0.15, 0.30]), 4)
    drawer = Box(np.array([0.56, -0.1, 0.08]), np.array([0.60, 0.1, 0.2]), 5)
    dec, label = _decomposed([floor, cabinet, drawer])
    obj = dec.mask("object")
    assert (label[:, -8:] == 4).any()  # it does run out of view
    assert (obj & (label == 4)).sum() > 0.7 * (label == 4).sum()


def test_a_thin_slab_on_a_stand_is_the_lid_and_the_stand_around_it_stands_for_its_body():
    # A closed laptop 1.6 cm thick (darker than its stand) on a stand, the image's centre on
    # the laptop: its sides are too low to stand on the stand, so the stand is joined to it in
    # 3D; the stand carries it (the laptop's top is inside the stand's outline and above it)
    # and is its support, not its lid. The laptop shows no base apart from its lid: the
    # stand's ring around the lid stands in for the body (the anchor to track and hinge on).
    from synthetic_rgbd import Box, calibration, render

    from relafford_drake.perception.pointcloud import depth_to_points

    calib = calibration()
    floor = Box(*map(np.asarray, FLOOR[:2]), 3)
    stand = Box(np.array([0.5, -0.35, 0.0]), np.array([1.05, 0.35, 0.14]), 4)
    slab_lo, slab_hi = np.array([0.66, -0.13, 0.14]), np.array([0.90, 0.13, 0.156])
    depth, label = render([floor, stand, Box(slab_lo, slab_hi, 5)], calib)
    color = np.full(depth.shape + (4,), 160, np.uint8)
    color[label == 5, :3] = 60
    dec = decompose(color, depth, calib.intrinsics(), calib.X_PC)
    lid, body = dec.mask("lid"), dec.mask("body")
    assert (lid & (label == 5)).sum() > 0.5 * (label == 5).sum()
    assert (lid & (label == 5)).sum() > 0.95 * lid.sum()  # none of the stand
    assert body.sum() > 100 and (body & (label == 4)).sum() > 0.95 * body.sum()
    pts = depth_to_points(depth, calib.intrinsics(), calib.X_PC, mask=body)
    beyond = np.maximum(slab_lo[:2] - pts[:, :2], pts[:, :2] - slab_hi[:2]).max(axis=1)
    assert np.all(beyond < 0.03)  # a ring around the lid's outline, not the whole stand


def _table_scene(top, drawer, legs_x, legs_y, params=None):
    """A table on the floor: its top and drawer front (``(lo, hi)`` corners), four legs 3 cm
    square at ``legs_x`` × ``legs_y`` up to the top's underside, the drawer's front darker
    than the table. Returns the decomposition and the label image (top 4, drawer 5)."""
    from synthetic_rgbd import Box, calibration, render

    calib = calibration()
    floor = Box(*map(np.asarray, FLOOR[:2]), 3)
    under = top[0][2]
    boxes = [
        floor,
        Box(np.asarray(top[0]), np.asarray(top[1]), 4),
        Box(np.asarray(drawer[0]), np.asarray(drawer[1]), 5),
        *(
            Box(np.array([x, y, 0.0]), np.array([x + 0.03, y + 0.03, under]), 6)
            for x in legs_x
            for y in legs_y
        ),
    ]
    depth, label = render(boxes, calib)
    color = np.full(depth.shape + (4,), 150, np.uint8)
    color[label == 5, :3] = 90  # the drawer's front is darker than the table
    return decompose(color, depth, calib.intrinsics(), calib.X_PC, params), label


def test_a_drawer_front_under_a_tables_overhang_is_the_tables():
    # A table's top (seen from above, the seed) overhangs its drawer's front by 2.5 cm, too
    # far to be joined to it in 3D; the front hangs from the top inside its outline, and is
    # the object's (the panel to open), with the top.
    dec, label = _table_scene(
        ([0.6, -0.3, 0.415], [1.0, 0.3, 0.43]),
        ([0.625, -0.22, 0.25], [0.635, 0.22, 0.415]),
        (0.62, 0.95),
        (-0.28, 0.25),
    )
    obj, panel = dec.mask("object"), dec.mask("panel")
    assert (obj & (label == 4)).sum() > 0.5 * (label == 4).sum()
    assert (panel & (label == 5)).sum() > 0.5 * (label == 5).sum()


def test_a_table_top_that_its_drawer_hangs_from_is_the_tables_when_the_drawer_is_the_seed():
    # The image centre falls on the drawer's front, 2 cm behind the edge of the table's top
    # and not joined to it in 3D; the top's own cluster is not large enough to take over the
    # seed (cluster_switch off). The drawer hangs from the top inside its outline: the top is
    # the object's, so that the anchor's box has its top (else the drawer's nearest face of
    # the box is the top, and the slide turns vertical).
    from relafford_drake.perception.geometric_segmentation import GeometricParams

    dec, label = _table_scene(
        ([0.6, -0.3, 0.34], [0.85, 0.3, 0.355]),
        ([0.62, -0.22, 0.2], [0.63, 0.22, 0.34]),
        (0.62, 0.80),
        (-0.26, 0.23),
        GeometricParams(cluster_switch=1e9),
    )
    h, w = label.shape
    assert label[h // 2, w // 2] == 5
    obj, panel = dec.mask("object"), dec.mask("panel")
    assert (obj & (label == 4)).sum() > 0.5 * (label == 4).sum()
    assert (panel & (label == 5)).sum() > 0.5 * (label == 5).sum()


def test_the_lid_overhanging_a_bins_walls_is_the_bins():
    # A bin 40 cm tall (the image centre on its front wall) under a lid that overhangs it by
    # 1.5 cm all round: the lid's top is not joined to the walls in 3D, and the walls reach
    # far deeper than a table's apron. The lid the seed hangs from is the object's, and the
    # lid (the part to lift), not the wall's rim.
    from synthetic_rgbd import Box

    floor = Box(*map(np.asarray, FLOOR[:2]), 3)
    body = Box(np.array([0.62, -0.15, 0.0]), np.array([0.85, 0.15, 0.40]), 4)
    lid = Box(np.array([0.605, -0.165, 0.415]), np.array([0.865, 0.165, 0.43]), 5)
    hinge = Box(np.array([0.84, -0.15, 0.40]), np.array([0.85, 0.15, 0.415]), 4)
    dec, label = _decomposed([floor, body, lid, hinge])
    h, w = label.shape
    assert label[h // 2, w // 2] == 4
    assert (dec.mask("lid") & (label == 5)).sum() > 0.5 * (label == 5).sum()
    assert (dec.mask("body") & (label == 4)).sum() > 0.5 * (label == 4).sum()


def test_a_pedestal_on_a_counter_gives_way_to_the_larger_object_above_it():
    # A toilet's pedestal (the image centre on it) stands on a counter, joined to it in 3D;
    # the bowl above overhangs it, 6 cm higher, joined to neither. Scored with the counter,
    # the pedestal's cluster would outweigh the bowl's; a cluster is scored off its support,
    # so the bowl's, much larger, is the object.
    from synthetic_rgbd import Box

    floor = Box(*map(np.asarray, FLOOR[:2]), 3)
    counter = Box(np.array([0.45, -0.45, 0.0]), np.array([1.1, 0.45, 0.14]), 4)
    pedestal = Box(np.array([0.64, -0.16, 0.14]), np.array([0.70, -0.06, 0.30]), 5)
    bowl = Box(np.array([0.60, -0.25, 0.36]), np.array([0.92, 0.12, 0.46]), 6)
    dec, label = _decomposed([floor, counter, pedestal, bowl])
    h, w = label.shape
    assert label[h // 2, w // 2] == 5
    obj = dec.mask("object")
    assert (obj & (label == 6)).sum() > 0.5 * (label == 6).sum()
    assert not (obj & (label == 4)).any()


def test_a_region_holding_a_top_and_a_front_is_split_where_its_normals_change_kind():
    # One region (no boundary found between them: a stand's rounded edge) whose upper 40 %
    # of pixels have horizontal normals (the top) and the rest not (the front): two regions
    # after the split. A region with only a sprinkle (3 %) of horizontal pixels is not split.
    import cv2

    from relafford_drake.perception.geometric_segmentation import split_mixed

    free = np.ones((60, 80), np.uint8)
    count, regions = cv2.connectedComponents(free, connectivity=4)
    assert count == 2
    level = np.zeros(free.shape, bool)
    level[:24] = True
    split = split_mixed(free, regions, count, level, 0.05, 300)
    n_after, _ = cv2.connectedComponents(split, connectivity=4)
    assert n_after - 1 == 2
    sprinkle = np.zeros(free.shape, bool)
    sprinkle[::6, ::6] = True
    assert split_mixed(free, regions, count, sprinkle, 0.05, 300) is None


def _window_scene(sash_y):
    """A slider window facing the robot on a sill block: a frame of four 4 cm bars (its front
    at x = 0.60), a sash flush with that front over the half ``sash_y`` (+1 or -1) and the
    fixed pane 2 cm behind it over the other half, each a glass slab inside 2 cm stiles
    coplanar with its own front (labels: frame 1, sash glass 2 and stiles 5, pane 6 and 7)."""
    from synthetic_rgbd import Box

    def box(lo, hi, label):
        return Box(np.asarray(lo, float), np.asarray(hi, float), label)

    z0, z1, w = 0.25, 0.60, 0.40
    parts = [
        box(FLOOR[0], FLOOR[1], 3),
        box([0.66, -0.5, 0.0], [0.90, 0.5, z0], 4),  # the sill block, behind the frame
        box([0.60, -w, z1 - 0.04], [0.66, w, z1], 1),
        box([0.60, -w, z0], [0.66, w, z0 + 0.04], 1),
        box([0.60, -w, z0], [0.66, -w + 0.04, z1], 1),
        box([0.60, w - 0.04, z0], [0.66, w, z1], 1),
    ]
    for side, x, glass, stile in ((sash_y, 0.60, 2, 5), (-sash_y, 0.62, 6, 7)):
        y0, y1 = sorted((0.0, side * (w - 0.04)))
        a, b = z0 + 0.04, z1 - 0.04
        parts += [
            box([x + 0.005, y0 + 0.02, a + 0.02], [x + 0.01, y1 - 0.02, b - 0.02], glass),
            box([x, y0, a], [x + 0.015, y0 + 0.02, b], stile),
            box([x, y1 - 0.02, a], [x + 0.015, y1, b], stile),
            box([x, y0, a], [x + 0.015, y1, a + 0.02], stile),
            box([x, y0, b - 0.02], [x + 0.015, y1, b], stile),
        ]
    return parts


@pytest.mark.parametrize("sash_y", [1.0, -1.0])
def test_a_windows_sash_is_the_front_glass_its_frame_surrounds(sash_y):
    """The frame and the sash's stiles are one plane facing the robot, the largest region:
    the sash is the glass that frame encloses nearest the robot, not the fixed pane behind."""
    from synthetic_rgbd import calibration, render

    calib = calibration()
    depth, label = render(_window_scene(sash_y), calib)
    # Glass is its own colour; the frame, the stiles and the sill are painted alike.
    palette = np.array([[200, 200, 200, 255], [90, 60, 40, 255], [150, 200, 220, 255]], np.uint8)
    color = palette[np.select([np.isin(label, [2, 6]), np.isin(label, [1, 4, 5, 7])], [2, 1], 0)]
    dec = decompose(color, depth, calib.intrinsics(), calib.X_PC)
    sash = dec.mask(role_of("sliding window"))
    assert (sash & (label == 2)).sum() > 0.7 * (label == 2).sum()
    assert not (sash & np.isin(label, [1, 6])).any()


def test_a_facing_region_left_without_pixels_is_no_pane():
    """A region id whose pixels a handle or a panel split took (cabinet seed 34 crashed on
    it) is skipped, not measured."""
    from relafford_drake.perception.geometric_segmentation import _pane

    regions = np.zeros((40, 60), int)
    regions[5:35, 5:55] = 1
    regions[10:30, 10:50] = 2
    mean_p = np.zeros((4, 3))
    mean_n = np.tile([-1.0, 0.0, 0.0], (4, 1))
    front = np.array([-1.0, 0.0, 0.0])
    # 1 is a frame round 2 (it fills 47 % of its box); 3 has no pixels.
    assert _pane(regions, [1, 2, 3], mean_p, mean_n, front) == [2]
    assert _pane(regions, [3, 1], mean_p, mean_n, front) is None


def test_a_blob_stands_out_of_the_object_only_where_the_surface_around_it_is_the_objects():
    # A table leg's foot seen before the counter it stands on: its ring is mostly the
    # boundaries around the thin leg (region 0), the rest the counter (region 2, not the
    # object's); a handle's ring is the door (region 1) with its outline's boundaries.
    from relafford_drake.perception.geometric_segmentation import on_object

    ring = np.ones((10, 10), bool)
    member = np.zeros((10, 10), bool)
    leg = np.zeros((10, 10), np.int32)
    leg[:, 8:] = 2  # the counter behind: a fifth of the ring
    leg[0, :3] = 1  # a sliver of the table's own leg
    member[leg == 1] = True
    assert not on_object(ring, leg, member, 0.6)
    handle = np.zeros((10, 10), np.int32)
    handle[:, 3:] = 1  # the door, its outline's boundaries the rest
    assert on_object(ring, handle, handle == 1, 0.6)
    # Mostly a region that is not the object's: an edge of the silhouette.
    edge = np.full((10, 10), 2, np.int32)
    edge[:, :3] = 1
    assert not on_object(ring, edge, edge == 1, 0.6)


def test_a_handle_seen_as_a_few_pixels_falls_back_to_its_panel(monkeypatch):
    # A flush pull seen as a sliver (fewer points than a part is made from): the graph is
    # built on the door panel, not refused as "handle not found".
    from relafford_drake.perception import segmentation

    class Sliver(LabelImageSegmenter):
        def mask(self, part, color, label, **frame):
            m = super().mask(part, color, label, **frame)
            if part.endswith("handle"):
                keep = np.zeros_like(m)
                ys, xs = np.nonzero(m)
                keep[ys[:8], xs[:8]] = True
                return keep
            return m

    monkeypatch.setattr(segmentation, "make_segmenter", lambda name, labels: Sliver(labels))
    _, noisy = evaluate_scene("microwave", 0, "sliver", ("clean", "depth_noise"))
    assert noisy["primary_fallback"] == "door" and noisy["registered"]


def test_an_object_of_slivers_on_a_counter_that_runs_out_of_view_is_found():
    """A thin faucet (1.2 cm bars) on a counter that runs out of the image: no one region of
    it is sizable (its faces are a few pixels wide), and the counter touches the border, so
    no region seeds an object (real faucet 1343 ended ``perception_failed``). What stands on
    the counter inside its outline is the object: its body and its crown are found, the
    counter left out."""
    from synthetic_rgbd import Box, calibration, render

    calib = calibration(640, 480)
    floor = Box(*map(np.asarray, FLOOR[:2]), 3)
    counter = Box(np.array([0.3, -0.9, 0.0]), np.array([1.8, 0.9, 0.1]), 4)
    column = Box(np.array([0.74, -0.006, 0.1]), np.array([0.752, 0.006, 0.35]), 5)
    spout = Box(np.array([0.66, -0.006, 0.30]), np.array([0.74, 0.006, 0.312]), 5)
    depth, label = render([floor, counter, column, spout], calib)
    color = np.full(depth.shape + (4,), 128, np.uint8)
    faucet = label == 5
    seg = GeometricSegmenter()
    frame = {"depth": depth, "K": calib.intrinsics(), "X_WC": calib.X_PC}
    prompts = ("handle", "faucet body", "crown")
    body = seg.mask("faucet body", color, None, prompts=prompts, **frame)
    crown = seg.mask("crown", color, None, **frame)
    assert (body & faucet).sum() > 0.7 * faucet.sum()
    assert (body & (label == 4)).sum() < 0.02 * body.sum()
    assert crown.any() and (crown & ~faucet).sum() < 0.1 * crown.sum()


def test_the_crown_is_what_the_object_holds_highest_and_the_body_is_the_rest():
    # A faucet's column with a cross handle on top (darker), on the floor: the crown is the
    # cross, and the body asked beside it leaves it out. A cabinet's flat top is too wide to
    # be a crown.
    from synthetic_rgbd import Box, calibration, render

    floor = Box(*map(np.asarray, FLOOR[:2]), 3)
    column = Box(np.array([0.68, -0.04, 0.0]), np.array([0.76, 0.04, 0.25]), 4)
    plate = Box(np.array([0.62, -0.1, 0.0]), np.array([0.82, 0.1, 0.03]), 4)
    arm_x = Box(np.array([0.66, -0.01, 0.25]), np.array([0.78, 0.01, 0.27]), 5)
    arm_y = Box(np.array([0.71, -0.06, 0.25]), np.array([0.73, 0.06, 0.27]), 5)
    calib = calibration(640, 480)
    depth, label = render([floor, plate, column, arm_x, arm_y], calib)
    color = np.full(depth.shape + (4,), 150, np.uint8)
    color[label == 5, :3] = 60
    seg = GeometricSegmenter()
    frame = {"depth": depth, "K": calib.intrinsics(), "X_WC": calib.X_PC}
    crown = seg.mask("crown", color, None, **frame)
    cross = label == 5
    assert (crown & cross).sum() > 0.6 * cross.sum()
    assert (crown & ~cross).sum() < 0.2 * crown.sum()
    body = seg.mask("faucet body", color, None, prompts=("handle", "faucet body", "crown"), **frame)
    assert not (body & crown).any() and (body & (label == 4)).sum() > 1000
    dec, _ = _decomposed([floor, Box(np.array([0.6, -0.3, 0.0]), np.array([1.0, 0.3, 0.4]), 4)])
    assert not dec.mask("crown").any()
