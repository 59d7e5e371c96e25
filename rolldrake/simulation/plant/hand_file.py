"""A generated hand kept as an SDF file (`rolldrake hand`): the fingers of
`generated_hand.design_hand` written with the numbers `add_generated_hand`
gives the plant, so that the plant parsed from the file is the same
multibody system (same bodies, joints and actuators in the same order, same
inertias, joint limits, pad geometry and proximity properties).

Each finger is a nested model `hand::<finger>` whose first joint's parent is
the world (a link `base` welded to it carries only the base's visual); link
k's pose at zero joint angles is written relative to link k-1 (the joint at
link k-1's tip); the distal joint sits at the stem's foot behind the
contact (`generated_hand.distal_joint_pose`). The nominal posture is the middle of the joint limits
(docs/decisions/hands-and-physical-numbers.md), nominal +- LIMIT_SPAN as in
the generated hand (SDF 1.9 has no default joint angle; a run starts from
the pad-tangent posture nearest the nominal one, `initial.py`). Only
the pads collide and no collision filter group is needed (the generated hand
has none; Drake filters the bodies a joint connects in both).
"""

from __future__ import annotations

import numpy as np
from pydrake.multibody.tree import SpatialInertia

from rolldrake.analysis.grasp import Grasp
from rolldrake.simulation.plant.generated_hand import distal_joint_pose, link_geometry, pad_friction, stem_geometry
from rolldrake.simulation.plant.hand_design import LIMIT_SPAN, LINK_COLOR, PAD_COLOR, FingerDesign, GeneratedHand
from rolldrake.simulation.plant.objects import ContactParameters, object_friction


def num(x: float) -> str:
    """A float written so that it reads back as the same double."""
    return repr(float(x))


def _pose(x=0.0, y=0.0, yaw=0.0, relative_to: str | None = None) -> str:
    rel = f' relative_to="{relative_to}"' if relative_to else ""
    return f"<pose{rel}>{num(x)} {num(y)} 0 0 0 {num(yaw)}</pose>"


def _box(size) -> str:
    return f"<geometry><box><size>{' '.join(num(s) for s in size)}</size></box></geometry>"


def _color(rgba) -> str:
    return f"<material><diffuse>{' '.join(num(c) for c in rgba)}</diffuse></material>"


def _inertial(mass: float, size, centre) -> list[str]:
    """The box inertia `add_generated_hand` gives a link (about its centre)."""
    M = SpatialInertia.SolidBoxWithMass(mass, *size)
    I_ = M.CalcRotationalInertia().CopyToFullMatrix3()
    return [
        "<inertial>",
        f"  {_pose(*centre)}",
        f"  <mass>{num(mass)}</mass>",
        f"  <inertia><ixx>{num(I_[0, 0])}</ixx><iyy>{num(I_[1, 1])}</iyy><izz>{num(I_[2, 2])}</izz>"
        "<ixy>0</ixy><ixz>0</ixz><iyz>0</iyz></inertia>",
        "</inertial>",
    ]


def _proximity(contact: ContactParameters, mu: float) -> list[str]:
    """`objects.proximity(contact, mu)` (rigid hydroelastic) in Drake's SDF tags."""
    return [
        "<drake:proximity_properties>",
        f"  <drake:mu_dynamic>{num(mu)}</drake:mu_dynamic>",
        f"  <drake:mu_static>{num(mu)}</drake:mu_static>",
        f"  <drake:point_contact_stiffness>{num(contact.point_stiffness)}</drake:point_contact_stiffness>",
        f"  <drake:hunt_crossley_dissipation>{num(contact.hunt_crossley_dissipation)}"
        "</drake:hunt_crossley_dissipation>",
        "  <drake:rigid_hydroelastic/>",
        "</drake:proximity_properties>",
    ]


def finger_sdf(d: FingerDesign, mu_pad: float, gen: GeneratedHand, contact: ContactParameters) -> list[str]:
    """The nested model of one finger (lines, unindented)."""
    s, depth = len(d.q), d.thickness
    lines = [
        f'<model name="{d.name}">',
        '  <link name="base">',  # welded to the world: the generated hand's base cylinder (visual only)
        f"    {_pose(d.o[0][0], d.o[0][1])}",
        '    <visual name="base_visual">',
        f"      <geometry><cylinder><radius>{num(1.5 * d.link_width)}</radius><length>{num(1.5 * depth)}</length>"
        "</cylinder></geometry>",
        f"      {_color([0.3, 0.3, 0.3, 1.0])}",
        "    </visual>",
        "  </link>",
        '  <joint name="base_weld" type="fixed"><parent>world</parent><child>base</child></joint>',
    ]
    J = distal_joint_pose(d)  # the distal joint's frame in the pad frame
    J_xy, J_yaw = J.translation()[:2], np.arctan2(J.rotation().matrix()[1, 0], J.rotation().matrix()[0, 0])
    for k in range(s):
        distal = k == s - 1
        Lk, w, centre_X = link_geometry(d, k)
        centre = tuple(centre_X.translation()[:2])
        body = [f'<link name="link{k + 1}">']
        if k == 0:  # joint 1 at the base frame, at zero joint angle
            body.append("  " + _pose(d.o[0][0], d.o[0][1], d.a[0] - d.q[0]))
        elif distal:  # the pad frame is the joint frame (at link k's tip) times the inverse of J
            Ji = J.inverse()
            yaw = np.arctan2(Ji.rotation().matrix()[1, 0], Ji.rotation().matrix()[0, 0])
            t = Ji.translation()
            body.append("  " + _pose(d.lengths[k - 1] + t[0], t[1], yaw, relative_to=f"link{k}"))
        else:
            body.append("  " + _pose(d.lengths[k - 1], 0.0, 0.0, relative_to=f"link{k}"))
        body += ["  " + line for line in _inertial(gen.link_mass, (Lk, w, depth), centre)]
        name, vis = ("pad_visual", (Lk, w, 1.5 * depth)) if distal else (f"link{k + 1}_visual", (Lk, w, depth))
        body += [
            f'  <visual name="{name}">',
            f"    {_pose(*centre)}",
            f"    {_box(vis)}",
            f"    {_color(PAD_COLOR if distal else LINK_COLOR)}",
            "  </visual>",
        ]
        if distal:
            (sw, sl), X_stem = stem_geometry(d)
            body += [
                '  <visual name="stem_visual">',
                f"    {_pose(*X_stem.translation()[:2])}",
                f"    {_box((sw, sl, depth))}",
                f"    {_color(LINK_COLOR)}",
                "  </visual>",
                '  <collision name="pad">',
                f"    {_pose(Lk / 2, -d.pad_depth / 2)}",
                f"    {_box((Lk, d.pad_depth, 1.5 * depth))}",
                *("    " + line for line in _proximity(contact, mu_pad)),
                "  </collision>",
            ]
        body.append("</link>")
        joint_pose = [f"  {_pose(J_xy[0], J_xy[1], J_yaw)}"] if distal else []
        lo, hi = d.q[k] - LIMIT_SPAN, d.q[k] + LIMIT_SPAN
        body += [
            f'<joint name="j{k + 1}" type="revolute">',
            *joint_pose,
            f"  <parent>{'world' if k == 0 else f'link{k}'}</parent>",
            f"  <child>link{k + 1}</child>",
            f"  <axis><xyz>0 0 1</xyz><limit><lower>{num(lo)}</lower><upper>{num(hi)}</upper></limit></axis>",
            "</joint>",
        ]
        lines += ["  " + line for line in body]
    lines.append("</model>")
    return lines


def hand_sdf(
    designs: list[FingerDesign], grasp: Grasp, gen: GeneratedHand, contact: ContactParameters, note: str = ""
) -> str:
    """The SDF text of the generated hand `designs` (from `design_hand(grasp,
    gen)`), pads with the friction combining with the objects' to the grasp's.
    Raises HandError as `add_generated_hand` does when that friction cannot be reached."""
    mu_o = object_friction(grasp)
    body = []
    for d, fc in zip(designs, grasp.finger_contacts):
        mu_pad = pad_friction(d, fc, mu_o)
        body += ["    " + line for line in finger_sdf(d, mu_pad, gen, contact)]
    comment = " ".join(note.replace("--", "-").split())
    head = ['<?xml version="1.0"?>']
    if comment:
        head.append(f"<!-- {comment} -->")
    return "\n".join([*head, '<sdf version="1.9">', '  <model name="hand">', *body, "  </model>", "</sdf>", ""])
