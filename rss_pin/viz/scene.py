"""The 3-D scene: both platforms of the lab, their payloads and the contact force, in viser.

Each platform is drawn by Pinocchio's own :class:`pinocchio.visualize.ViserVisualizer` from the
``<visual>`` geometry of its URDF (the xacro gives the track or pedestal, the carriage, the legs'
cylinders and rods, the plate and the sensor) plus the shapes of the hardware its sensor carries
(:class:`~rss_pin.simulator.lab.Solid`, fixed to the plate's joint), so every body is placed by
Pinocchio's forward kinematics of the platform's full closed configuration
(:func:`~rss_pin.platform.kinematics.closed_configuration`). Each platform's nodes hang under a
frame ``/<platform>`` placed at the platform's {0} in the lab frame {L}.

:class:`LabScene` needs a ``viser.ViserServer``; pass one bound to ``127.0.0.1`` on a port of your
choosing (``initViewer(port=...)`` does not reach viser 1.1: it would take 8080).
"""

from __future__ import annotations

from dataclasses import dataclass

import coal
import numpy as np
import pinocchio as pin

from ..platform.model import Platform
from ..simulator.lab import Lab, Side

#: Colours (RGBA, 0..1) of the hardware on each side, and of the contact arrow.
HARDWARE_RGBA = {"chaser": (0.80, 0.20, 0.20, 1.0), "target": (0.20, 0.62, 0.35, 1.0), None: (0.6, 0.6, 0.6, 1.0)}
ARROW_RGB = (250, 200, 20)
ARROW_METRES_PER_NEWTON = 1.0 / 2000.0  # the contact force's arrow: 1 m per 2 kN
ARROW_MIN_FORCE = 1.0  # N: below this the arrow is hidden


def visual_model(platform: Platform, side: Side | None = None) -> pin.GeometryModel:
    """A platform's visual geometry: its URDF's ``<visual>`` elements, and the hardware on its sensor.

    Args:
        platform: The platform.
        side: The layout's side, whose hardware's shapes are attached to the plate's joint
            (``None``: the platform alone).

    Returns:
        The geometry model.
    """
    gm = pin.buildGeomFromUrdfString(platform.model, platform.urdf, pin.GeometryType.VISUAL)
    if side is None:
        return gm
    model = platform.model
    fts = model.frames[model.getFrameId("fts")]
    rgba = np.array(HARDWARE_RGBA.get(side.name, HARDWARE_RGBA[None]))
    for solid in side.solids:
        if solid.kind == "box":
            geom = coal.Box(*solid.size)
        else:
            geom = coal.Cylinder(solid.size[0], solid.size[1])
        obj = pin.GeometryObject(f"hardware_{solid.name}", fts.parentJoint, model.getFrameId("fts"),
                                 fts.placement * solid.placement, geom)
        obj.meshColor = rgba
        gm.addGeometryObject(obj)
    return gm


@dataclass(eq=False)
class _Drawn:
    """One platform in the scene."""

    key: str  # the scene's name for it: the platform's name
    platform: Platform
    side: Side | None
    T_L0: pin.SE3
    geometry: pin.GeometryModel
    viz: object  # ViserVisualizer
    root: object  # the frame handle /<key>


def _wxyz(R) -> np.ndarray:
    return pin.Quaternion(np.asarray(R)).coeffs()[[3, 0, 1, 2]]


def _assign(handle, attr: str, value: np.ndarray) -> None:
    """Set a node's ``position`` or ``wxyz`` exactly. viser drops an update within ``np.allclose``
    of the node's current value (rtol 1e-5: 30 um at 3 m), so a node that moved a little would keep
    its old pose; such an update is forced through a value far from both (the two messages go out
    in the same atomic batch, so a client never draws the detour)."""
    setattr(handle, attr, value)
    if np.abs(getattr(handle, attr) - value).max() > 1e-12:
        setattr(handle, attr, value + 1.0)
        setattr(handle, attr, value)


def _place(viz, geometry_type=pin.GeometryType.VISUAL) -> None:
    """A ViserVisualizer's visual nodes at Pinocchio's placements of its current data, exactly."""
    pin.updateGeometryPlacements(viz.model, viz.data, viz.visual_model, viz.visual_data)
    prefix = viz.viewerRootNodeName + "/visual/"
    for obj, M in zip(viz.visual_model.geometryObjects, viz.visual_data.oMg, strict=True):
        handle = viz.frames[prefix + obj.name]
        _assign(handle, "position", np.array(M.translation))
        _assign(handle, "wxyz", _wxyz(M.rotation))


class LabScene:
    """Both platforms (or one) in the lab frame, on a viser server.

    Args:
        server: A ``viser.ViserServer``.
        lab: The lab layout: where each platform stands and what its sensor carries.
        platforms: The platforms to draw, by name (default: both sides' platforms).
    """

    def __init__(self, server, lab: Lab, platforms=None):
        from pinocchio.visualize import ViserVisualizer

        self.server = server
        self.lab = lab
        sides = {s.platform.name: s for s in (lab.chaser, lab.target)}
        names = list(sides) if platforms is None else list(platforms)
        self.drawn: dict[str, _Drawn] = {}
        server.scene.set_up_direction("+z")
        server.scene.add_grid("/floor", width=16.0, height=8.0, cell_size=0.5, position=(0.7, 0.0, 0.0))
        for name in names:
            side = sides[name]
            P = side.platform
            T = side.T_L0
            root = server.scene.add_frame(f"/{name}", position=T.translation, wxyz=_wxyz(T.rotation),
                                          show_axes=False)
            gm = visual_model(P, side)
            viz = ViserVisualizer(P.model, pin.GeometryModel(), gm)
            viz.initViewer(viewer=server)
            viz.loadViewerModel(rootNodeName=f"/{name}")
            self.drawn[name] = _Drawn(name, P, side, T.copy(), gm, viz, root)
        self.arrow = server.scene.add_arrows("/contact", np.array([[[0.0, 0.0, 0.0], [1.0, 0.0, 0.0]]]),
                                             ARROW_RGB, shaft_radius=0.03, head_radius=0.07, head_length=0.15,
                                             visible=False)
        self._frame_camera()

    def _frame_camera(self) -> None:
        """Point the initial camera at the platforms from the side and above."""
        centres = np.array([d.T_L0.translation for d in self.drawn.values()])
        c = centres.mean(axis=0) + np.array([0.0, 0.0, 2.0])
        span = max(6.0, float(np.ptp(centres[:, 0])) + 6.0)
        cam = self.server.initial_camera
        cam.look_at = tuple(c)
        cam.position = tuple(c + np.array([0.25 * span, -0.8 * span, 0.3 * span]))
        cam.up = (0.0, 0.0, 1.0)

    def show(self, configurations: dict, contact: tuple | None = None) -> None:
        """Place the platforms and the contact arrow.

        Args:
            configurations: ``{name: q}``, each platform's full configuration; a name left out stays
                where it is.
            contact: ``(point_L, force_L)``, the arrow :data:`ARROW_METRES_PER_NEWTON` long a newton;
                hidden when ``None`` or below :data:`ARROW_MIN_FORCE`.
        """
        with self.server.atomic():
            for name, q in configurations.items():
                viz = self.drawn[name].viz
                pin.forwardKinematics(viz.model, viz.data, np.asarray(q, float))
                _place(viz)
            if contact is None or not np.linalg.norm(contact[1]) >= ARROW_MIN_FORCE:
                self.arrow.visible = False
            else:
                p, f = np.asarray(contact[0], float), np.asarray(contact[1], float)
                self.arrow.points = np.array([[p, p + ARROW_METRES_PER_NEWTON * f]])
                self.arrow.visible = True

    def node_poses(self) -> dict[str, pin.SE3]:
        """Every visual node's pose in {L} as the scene holds it: what a client draws.

        Returns:
            ``{node name: pose}``, its frame's placement times the node's own.
        """
        out = {}
        for name, d in self.drawn.items():
            root = pin.SE3(pin.Quaternion(*d.root.wxyz).matrix(), np.asarray(d.root.position, float))
            prefix = f"/{name}/visual/"
            for node, handle in d.viz.frames.items():
                if node.startswith(prefix):
                    M = pin.SE3(pin.Quaternion(*handle.wxyz).matrix(), np.asarray(handle.position, float))
                    out[f"{name}/{node[len(prefix):]}"] = root * M
        return out
