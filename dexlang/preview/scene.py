"""The 3-D scene of a plan in Viser, in the hand frame ``C_h``, and its per-step update.

Scene node names (server side, stable, used by the tests):

* ``/hand/palm``; per finger ``/hand/<finger>/link<k>`` and ``/hand/<finger>/joint<k>``
  (``k`` from 1, placed at Pinocchio's ``oMi`` of the link's joint) and ``/hand/<finger>/tip``
  (the fingertip hemisphere at ``C_f``); URDF visual meshes as ``/hand/visual/<name>``;
* ``/object`` (the object frame ``C_o``) with ``/object/shape``;
* ``/environment/<name>`` (table slab, hole block); ``/path/object`` (the planned path);
* ``/hole_error/<hole>/declared``, ``/hole_error/<hole>/axis`` and
  ``/hole_error/<hole>/declared_axis``, ``/labels/<hole>``: a hole with an ``error`` - a ghost
  of the block where the program believes the hole is, both holes' axes and the error in words;
* per contact finger ``/contacts/<finger>`` (contact frame: z = the object's outward normal)
  with ``cone_true``, ``cone_linear`` and ``point``; ``/forces/<finger>/manipulation``,
  ``/forces/<finger>/grasp`` and ``/forces/<finger>/total`` (see :meth:`PreviewScene._place_force_arrows`:
  drawn from the contact outward, inside the cone opening outward);
* ``/wrench/force`` and ``/wrench/moment`` (the external wrench at the object origin);
* ``/labels/move``: a caption above the object with the move kind, phase and last event;
* frames on demand under ``/frames/`` (hand, object, fingertips, contacts).

:meth:`PreviewScene.show_step` moves node poses and arrow end points inside one
``server.atomic()`` block; colours are only sent when they change.
"""

from __future__ import annotations

from typing import Any, Literal

import numpy as np
import trimesh
import viser
import viser.transforms as vtf
from msgspec import Struct, field

from dexlang import colors
from dexlang.contacts import ContactSpec
from dexlang.preview import meshes
from dexlang.preview.plan_view import PlanView
from dexlang.preview.skeleton import HandSkeleton, VisualMesh, load_urdf_visuals

__all__ = ["ConeMode", "SceneScales", "PreviewScene"]

ConeMode = Literal["true", "linearised", "both", "none"]

#: The fingers are drawn see-through, so that the force arrows leaving the contacts outward
#: (along the fingertip and its link) stay visible.
_FINGER_OPACITY = 0.45
#: A force arrow's shaft radius, in link radii.
_ARROW_SHAFT = 0.7
#: How far above a hole's mouth its axis is drawn, in scene extents (above the grasped peg).
_HOLE_AXIS = 1.6


def _wxyz(rotation: np.ndarray) -> np.ndarray:
    """Quaternion (w, x, y, z) of a rotation matrix."""
    return vtf.SO3.from_matrix(np.asarray(rotation, dtype=float)).wxyz


def _finite(vector: np.ndarray) -> bool:
    """Whether every component is finite."""
    return bool(np.all(np.isfinite(vector)))


class SceneScales(Struct, frozen=True):
    """Sizes derived from the plan: lengths in m, arrow scales in m/N and m/(N·m)."""

    extent: float
    link_radius: float
    cone_height: float
    force: float
    moment: float

    @staticmethod
    def of(view: PlanView, skeleton: HandSkeleton) -> SceneScales:
        """Scales that keep the largest force arrow at 40 % of the scene extent.

        The extent spans the object's path, the fingertips and the finger bases.
        """
        points = np.vstack([view.object_positions, view.tip_positions.reshape(-1, 3), skeleton.base_points])
        extent = max(view.extent(), float(np.max(np.ptp(points, axis=0))))
        link = skeleton.link_length_scale()
        forces = [np.nan_to_num(np.linalg.norm(t.force, axis=1)) for t in view.contacts.values()]
        forces.append(np.nan_to_num(np.linalg.norm(view.external[:, :3], axis=1)))
        biggest = max((float(np.max(f, initial=0.0)) for f in forces), default=0.0)
        moment = float(np.max(np.nan_to_num(np.linalg.norm(view.external[:, 3:], axis=1)), initial=0.0))
        return SceneScales(
            extent=extent,
            link_radius=max(0.06 * link, 0.0015),
            cone_height=0.25 * extent,
            force=0.4 * extent / biggest if biggest > 0 else 0.0,
            moment=0.3 * extent / moment if moment > 0 else 0.0,
        )


class _ContactNodes(Struct):
    """The scene nodes of one finger's contact."""

    frame: viser.FrameHandle
    cone_true: viser.MeshHandle
    cone_linear: viser.MeshHandle
    point: viser.IcosphereHandle
    manipulation: viser.ArrowsHandle
    grasp: viser.ArrowsHandle
    total: viser.ArrowsHandle
    axes: viser.FrameHandle
    last_color: tuple[int, int, int] | None = None


class _Visibility(Struct):
    """Display options and problems met while building."""

    frames: bool = False
    cone_mode: ConeMode = "true"
    forces: bool = True
    problems: list[str] = field(default_factory=list)


class PreviewScene:
    """Builds the scene for ``view`` on ``server`` and moves it to any step."""

    def __init__(
        self, server: viser.ViserServer, view: PlanView, skeleton: HandSkeleton, urdf: str | None = None
    ) -> None:
        self.server = server
        self.view = view
        self.skeleton = skeleton
        self.scales = SceneScales.of(view, skeleton)
        self.state = _Visibility()
        self.step = 0
        self._nodes: dict[str, Any] = {}
        self.margin_reference = self._margin_reference()
        self._build(urdf)
        self.show_step(0)

    # ------------------------------------------------------------------ building
    def _add(self, handle: Any) -> Any:
        """Remember a created node by name."""
        self._nodes[handle.name] = handle
        return handle

    def _margin_reference(self) -> float:
        """The margin that counts as comfortable: the plan's largest finite margin."""
        finite = self.view.margins[np.isfinite(self.view.margins)]
        top = float(np.max(finite)) if finite.size else 0.0
        return top if top > 0 else 1.0

    def _build(self, urdf: str | None) -> None:
        """Create every node (in one atomic block) and place the camera."""
        scene = self.server.scene
        scene.set_up_direction(tuple(self._up()))
        with self.server.atomic():
            self._add(scene.add_frame("/hand", show_axes=False))
            self._build_hand(urdf)
            self._build_object()
            self._build_environment()
            self._build_path()
            self._build_contacts()
            self._build_wrench()
            self._build_frames()
            self._build_caption()
        self._place_camera()

    def _up(self) -> np.ndarray:
        """The scene's up direction: the table normal, else the hole axis, else the hand's z."""
        for part in self.view.environment:
            if part.get("kind") == "table":
                return np.asarray(part["normal"], dtype=float)
        for part in self.view.environment:
            if part.get("kind") == "hole":
                return np.asarray(part["pose"]["rotation"], dtype=float)[:, 2]
        return np.array([0.0, 0.0, 1.0])

    def _place_camera(self) -> None:
        """Look at the hand and object from above and aside."""
        up = self._up() / np.linalg.norm(self._up())
        target = 0.5 * (self.view.object_positions[0] + self.skeleton.base_points.mean(axis=0))
        side = meshes.rotation_z_to(up)[:, 0]
        offset = 1.6 * self.scales.extent * (0.8 * side - 0.8 * np.cross(up, side) + 0.6 * up)
        camera = self.server.initial_camera
        camera.look_at = tuple(target)
        camera.position = tuple(target + offset)
        camera.up = tuple(up)
        camera.near = 0.002
        camera.far = 50.0

    def _mesh(
        self, name: str, mesh: trimesh.Trimesh, color: tuple[int, int, int], **kwargs: Any
    ) -> viser.MeshHandle:
        """Add a trimesh as a simple mesh (its colour can change later)."""
        return self._add(
            self.server.scene.add_mesh_simple(
                name,
                np.asarray(mesh.vertices, dtype=np.float32),
                np.asarray(mesh.faces, dtype=np.uint32),
                color=color,
                **kwargs,
            )
        )

    def _build_hand(self, urdf: str | None) -> None:
        """Palm, links, joints, fingertip hemispheres and URDF visuals."""
        sk, sc = self.skeleton, self.scales
        self._mesh(
            "/hand/palm",
            meshes.palm_mesh(sk.base_points, 1.2 * sc.link_radius, 2.5 * sc.link_radius),
            colors.PALM,
        )
        for link in sk.links:
            finger = sk.finger_names[link.finger]
            self._mesh(
                f"/hand/{finger}/link{link.index + 1}",
                meshes.link_cylinder(link.vector, sc.link_radius),
                colors.LINK,
                opacity=_FINGER_OPACITY,
            )
            self._mesh(
                f"/hand/{finger}/joint{link.index + 1}",
                meshes.joint_cylinder(link.axis, 1.5 * sc.link_radius, 3.5 * sc.link_radius),
                colors.JOINT,
                opacity=_FINGER_OPACITY,
            )
        for finger, info in zip(sk.finger_names, self.view.hand.fingers, strict=True):
            self._mesh(
                f"/hand/{finger}/tip", meshes.hemisphere(info.tip_radius), colors.TIP, opacity=_FINGER_OPACITY
            )
        self.visuals: list[VisualMesh] = []
        if urdf:
            self.visuals, self.state.problems = load_urdf_visuals(sk.model, urdf)
            for visual in self.visuals:
                self._mesh(f"/hand/visual/{visual.name}", visual.mesh, visual.color, opacity=0.6)

    def _build_object(self) -> None:
        """The object frame with its shape."""
        self._add(self.server.scene.add_frame("/object", show_axes=False))
        self._mesh("/object/shape", meshes.object_mesh(self.view.object), colors.OBJECT, opacity=0.85)

    def _build_environment(self) -> None:
        """Table slabs and hole blocks."""
        for part in self.view.environment:
            name = f"/environment/{part.get('name', part.get('kind'))}"
            if part.get("kind") == "table":
                self._build_table(name, part)
            elif part.get("kind") == "hole":
                pose = part["pose"]
                block = meshes.hole_block(
                    float(part["diameter"]),
                    float(part["depth"]),
                    float(part.get("chamfer_width", 0.0)),
                    float(part.get("chamfer_angle", 0.0)),
                    np.asarray(part["size"], dtype=float),
                )
                self._mesh(
                    name,
                    block,
                    colors.HOLE,
                    wxyz=_wxyz(pose["rotation"]),
                    position=np.asarray(pose["position"], dtype=float),
                )
                if part.get("declared_pose") is not None:
                    self._build_hole_error(part, block)

    def _build_hole_error(self, part: dict[str, Any], block: trimesh.Trimesh) -> None:
        """A hole with an ``error``: where the program believes it is (the declared pose) beside
        where it really is (the world's pose) - the block's outline at the declared pose, both
        holes' axes from the bore's bottom to high above the mouth (real: red, declared: blue;
        the millimetres of an error show as the two lines part) and a label with the error (SI)."""
        real, declared = part["pose"], part["declared_pose"]
        name = f"/hole_error/{part['name']}"
        self._add(
            self.server.scene.add_line_segments(
                f"{name}/declared",
                meshes.feature_edges(block).astype(np.float32),
                colors.DECLARED_HOLE,
                thickness=2.5,
                thickness_units="screen",
                wxyz=_wxyz(declared["rotation"]),
                position=np.asarray(declared["position"], dtype=float),
            )
        )
        below, above = float(part["depth"]), _HOLE_AXIS * self.scales.extent
        tops = {}
        for node, pose, colour in (
            ("axis", real, colors.REAL_HOLE),
            ("declared_axis", declared, colors.DECLARED_HOLE),
        ):
            origin = np.asarray(pose["position"], dtype=float)
            axis = np.asarray(pose["rotation"], dtype=float)[:, 2]
            tops[node] = origin + above * axis
            self._add(
                self.server.scene.add_line_segments(
                    f"{name}/{node}",
                    np.array([[origin - below * axis, tops[node]]], dtype=np.float32),
                    colour,
                    thickness=3.0,
                    thickness_units="screen",
                )
            )
        error = ", ".join(
            f"{k} {v:+.4g} {'rad' if k.startswith('phi') else 'm'}" for k, v in part["error"].items()
        )
        self._add(
            self.server.scene.add_label(
                f"/labels/{part['name']}",
                f"{part['name']}: real (red) vs declared (blue), error {error}",
                position=tuple(tops["axis"]),
                font_screen_scale=0.9,
                anchor="bottom-center",
            )
        )

    def _build_table(self, name: str, part: dict[str, Any]) -> None:
        """A slab under the object whose top face is the table plane."""
        normal = np.asarray(part["normal"], dtype=float)
        point = np.asarray(part["point"], dtype=float)
        centre = self.view.object_positions[0]
        centre = centre - np.dot(centre - point, normal) * normal
        slab = meshes.table_slab(2.0 * self.scales.extent, 0.05 * self.scales.extent)
        self._mesh(
            name, slab, colors.TABLE, wxyz=_wxyz(meshes.rotation_z_to(normal)), position=centre, opacity=0.9
        )

    def _build_path(self) -> None:
        """The object's planned path as line segments."""
        points = self.view.object_positions
        if len(points) < 2:
            return
        segments = np.stack([points[:-1], points[1:]], axis=1)
        self._add(
            self.server.scene.add_line_segments(
                "/path/object", segments, colors.PATH, thickness=2.0, thickness_units="screen"
            )
        )

    def _build_contacts(self) -> None:
        """Per contact: frame, true cone, pyramid, point and force arrows."""
        scene, sc = self.server.scene, self.scales
        self.contacts: dict[str, _ContactNodes] = {}
        zero = np.zeros((1, 2, 3), dtype=np.float32)
        shaft = _ARROW_SHAFT * sc.link_radius  # as thick as the links, whatever the scene's size
        for finger, track in self.view.contacts.items():
            frame = self._add(scene.add_frame(f"/contacts/{finger}", show_axes=False))
            cone = self._mesh(
                f"/contacts/{finger}/cone_true",
                meshes.friction_cone(track.mu, sc.cone_height),
                (40, 180, 40),
                opacity=0.35,
                side="double",
                visible=track.has_cone,
            )
            pyramid = self._mesh(
                f"/contacts/{finger}/cone_linear",
                meshes.friction_pyramid(self._pyramid_section(finger), sc.cone_height),
                (40, 180, 40),
                opacity=0.3,
                side="double",
                wireframe=True,
                visible=False,
            )
            point = self._add(
                scene.add_icosphere(f"/contacts/{finger}/point", radius=1.2 * shaft, color=colors.TOTAL)
            )
            arrows = {
                role: self._add(
                    scene.add_arrows(
                        f"/forces/{finger}/{role}",
                        zero,
                        color,
                        shaft_radius=shaft * (0.6 if role == "total" else 1.0),
                        head_radius=shaft * 2.2,
                        head_length=shaft * 5.0,
                    )
                )
                for role, color in (
                    ("manipulation", colors.MANIPULATION),
                    ("grasp", colors.GRASP),
                    ("total", colors.TOTAL),
                )
            }
            axes = self._add(
                scene.add_frame(
                    f"/frames/contacts/{finger}",
                    axes_length=0.5 * sc.cone_height,
                    axes_radius=0.02 * sc.cone_height,
                    visible=False,
                )
            )
            self.contacts[finger] = _ContactNodes(
                frame, cone, pyramid, point, arrows["manipulation"], arrows["grasp"], arrows["total"], axes
            )

    def _pyramid_section(self, finger: str) -> np.ndarray:
        """The finger's linearised cone at a unit normal force, as its contact model has it (the
        first contact it makes; an empty polygon for a model without a cone)."""
        track = self.view.contacts[finger]
        info = self.view.plan.contact_info(finger, int(np.argmax(track.present)))
        assert info is not None
        spec = ContactSpec(info.model, info.mu, info.mu_n, info.fmax, finger)
        section = spec.kind.pyramid_section(spec, 1.0)
        return section if len(section) >= 3 else np.zeros((3, 2))  # no cone: a degenerate (hidden) mesh

    def _build_wrench(self) -> None:
        """The external force and moment arrows."""
        zero = np.zeros((1, 2, 3), dtype=np.float32)
        shaft = 0.04 * self.scales.extent
        self.wrench = {
            role: self._add(
                self.server.scene.add_arrows(
                    f"/wrench/{role}",
                    zero,
                    color,
                    shaft_radius=0.3 * shaft,
                    head_radius=0.7 * shaft,
                    head_length=1.6 * shaft,
                )
            )
            for role, color in (("force", colors.WRENCH_FORCE), ("moment", colors.WRENCH_MOMENT))
        }

    def _build_frames(self) -> None:
        """Frames shown on demand: hand, object, fingertips."""
        scene, length = self.server.scene, 0.3 * self.scales.extent
        radius = 0.03 * length
        self.frames = {
            "hand": self._add(
                scene.add_frame("/frames/hand", axes_length=length, axes_radius=radius, visible=False)
            ),
            "object": self._add(
                scene.add_frame("/frames/object", axes_length=length, axes_radius=radius, visible=False)
            ),
        }
        for finger in self.skeleton.finger_names:
            self.frames[f"tip:{finger}"] = self._add(
                scene.add_frame(
                    f"/frames/tips/{finger}", axes_length=0.5 * length, axes_radius=radius, visible=False
                )
            )

    def _build_caption(self) -> None:
        """A label above the object naming the move kind, phase and last event."""
        self.caption = self._add(
            self.server.scene.add_label(
                "/labels/move", self.view.caption(0), font_screen_scale=1.1, anchor="bottom-center"
            )
        )

    # ------------------------------------------------------------------ queries
    def node_names(self) -> list[str]:
        """Names of every scene node the preview created."""
        return sorted(self._nodes)

    def node(self, name: str) -> Any:
        """The handle of scene node ``name``."""
        return self._nodes[name]

    # ------------------------------------------------------------------ options
    def set_frames_visible(self, visible: bool) -> None:
        """Show or hide every frame under ``/frames/`` (and move them to the current step)."""
        self.state.frames = visible
        with self.server.atomic():
            for handle in self.frames.values():
                handle.visible = visible
            for nodes in self.contacts.values():
                nodes.axes.visible = visible
        self.show_step(self.step)

    def set_cone_mode(self, mode: ConeMode) -> None:
        """Which friction cones to draw: the true cone, the linearised pyramid, both or none."""
        self.state.cone_mode = mode
        self.show_step(self.step)

    def set_forces_visible(self, visible: bool) -> None:
        """Show or hide the contact force and external wrench arrows."""
        self.state.forces = visible
        self.show_step(self.step)

    # ------------------------------------------------------------------ per step
    def show_step(self, step: int) -> None:
        """Move the whole scene to plan step ``step``."""
        step = int(np.clip(step, 0, self.view.step_count - 1))
        self.step = step
        with self.server.atomic():
            self._show_hand(step)
            self._show_object(step)
            self._show_contacts(step)
            self._show_wrench(step)
            self._show_caption(step)
            if self.state.frames:
                self._show_frames(step)

    def _show_hand(self, step: int) -> None:
        """Links and joints from forward kinematics, tips from the plan."""
        view, sk = self.view, self.skeleton
        placements = sk.placements([view.joints[i][step] for i in range(len(sk.finger_names))])
        for link in sk.links:
            finger = sk.finger_names[link.finger]
            pose = placements[link.joint_id]
            wxyz, position = _wxyz(pose[:3, :3]), pose[:3, 3]
            for kind in ("link", "joint"):
                node = self._nodes[f"/hand/{finger}/{kind}{link.index + 1}"]
                node.wxyz, node.position = wxyz, position
        for i, finger in enumerate(sk.finger_names):
            node = self._nodes[f"/hand/{finger}/tip"]
            node.wxyz, node.position = _wxyz(view.tip_rotations[i, step]), view.tip_positions[i, step]
        for visual in self.visuals:
            pose = placements.get(visual.joint_id, np.eye(4)) @ visual.placement
            node = self._nodes[f"/hand/visual/{visual.name}"]
            node.wxyz, node.position = _wxyz(pose[:3, :3]), pose[:3, 3]

    def _show_object(self, step: int) -> None:
        """The object frame at its planned pose."""
        node = self._nodes["/object"]
        node.wxyz = _wxyz(self.view.object_rotations[step])
        node.position = self.view.object_positions[step]

    def _show_contacts(self, step: int) -> None:
        """Contact frames, cone visibility and colours, force arrows."""
        mode, scale = self.state.cone_mode, self.scales.force
        margin_fraction = float(self.view.margins[step]) / self.margin_reference
        for finger, nodes in self.contacts.items():
            track = self.view.contacts[finger]
            present = bool(track.present[step]) and _finite(track.point[step]) and _finite(track.normal[step])
            nodes.frame.visible = present
            if not present:
                for arrow in (nodes.manipulation, nodes.grasp, nodes.total):
                    arrow.visible = False
                continue
            p, n, tx = track.point[step], track.normal[step], track.tangent_x[step]
            rotation = np.column_stack([tx, np.cross(n, tx), n])
            nodes.frame.wxyz, nodes.frame.position = _wxyz(rotation), p
            nodes.cone_true.visible = track.has_cone and mode in ("true", "both")
            nodes.cone_linear.visible = track.has_cone and mode in ("linearised", "both")
            color = colors.margin_color(min(float(track.friction_slack()[step]), margin_fraction))
            if color != nodes.last_color:
                nodes.cone_true.color = color
                nodes.cone_linear.color = color
                nodes.last_color = color
            self._place_force_arrows(nodes, p, track.force_manipulation[step], track.force_grasp[step], scale)
            if self.state.frames:
                nodes.axes.wxyz, nodes.axes.position = _wxyz(rotation), p

    def _place_force_arrows(
        self, nodes: _ContactNodes, p: np.ndarray, f_p: np.ndarray, f_h: np.ndarray, scale: float
    ) -> None:
        """The contact force drawn from the contact outward: the arrows are the force the object
        exerts on the fingertip, ``-f`` (the finger pushes the object with ``f``, report sec.
        4.3's ``f = f_p + f_h``), so that they stay outside the object and inside the friction
        cone drawn at the contact (it opens outward) exactly when the contact does not slip:
        ``-f_p`` (manipulation) from the contact, then ``-f_h`` (grasp) from its head, and the
        total ``-f`` from the contact."""
        f_p, f_h = np.nan_to_num(f_p), np.nan_to_num(f_h)
        head_manip = p - scale * f_p
        head_total = head_manip - scale * f_h
        segments = {
            "manipulation": (p, head_manip),
            "grasp": (head_manip, head_total),
            "total": (p, head_total),
        }
        for role, (a, b) in segments.items():
            arrow = getattr(nodes, role)
            visible = self.state.forces and float(np.linalg.norm(b - a)) > 1e-6
            arrow.visible = visible
            if visible:
                arrow.points = np.array([[a, b]], dtype=np.float32)

    def _show_wrench(self, step: int) -> None:
        """The external wrench arrows at the object origin."""
        origin = self.view.object_positions[step]
        wrench = np.nan_to_num(self.view.external[step])
        for role, vector, scale in (
            ("force", wrench[:3], self.scales.force),
            ("moment", wrench[3:], self.scales.moment),
        ):
            arrow = self.wrench[role]
            tip = origin + scale * vector
            visible = self.state.forces and float(np.linalg.norm(tip - origin)) > 1e-6
            arrow.visible = visible
            if visible:
                arrow.points = np.array([[origin, tip]], dtype=np.float32)

    def _show_caption(self, step: int) -> None:
        """The caption above the object, its text sent only when it changes."""
        up = self._up() / np.linalg.norm(self._up())
        position = self.view.object_positions[step] + 0.45 * self.scales.extent * up
        text = self.view.caption(step)
        self.caption.position = position
        if text != self.caption.text:
            self.caption.text = text

    def _show_frames(self, step: int) -> None:
        """Object and fingertip frames (only while frames are shown)."""
        view = self.view
        self.frames["object"].wxyz = _wxyz(view.object_rotations[step])
        self.frames["object"].position = view.object_positions[step]
        for i, finger in enumerate(self.skeleton.finger_names):
            node = self.frames[f"tip:{finger}"]
            node.wxyz, node.position = _wxyz(view.tip_rotations[i, step]), view.tip_positions[i, step]
