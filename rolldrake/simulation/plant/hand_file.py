"""A generated hand kept as an SDF file (`rolldrake hand`): the fingers of
`generated_hand.design_hand` written from the same per-link numbers
(`generated_hand.finger_layout`) that `add_generated_hand` builds the plant
from, with the parser's arithmetic, so that the plant parsed from the file
is the same multibody system to the bit (same bodies, joints and actuators
in the same order, joint frames, inertias, joint limits, pad geometry and
proximity properties; docs/decisions/hand-file-round-trip.md).

Each finger is a nested model `hand::<finger>` whose first joint's parent is
the world (a link `base` welded to it carries only the base's visual); link
k's pose at zero joint angles is written relative to link k-1 (the joint at
link k-1's tip); the distal joint sits at the stem's foot behind the
contact (`generated_hand.finger_layout`). The nominal posture is the middle of the joint limits
(docs/decisions/hands-and-physical-numbers.md), nominal +- LIMIT_SPAN as in
the generated hand (SDF 1.9 has no default joint angle; a run starts from
the pad-tangent posture nearest the nominal one, `initial.py`). Only
the pads collide and no collision filter group is needed (the generated hand
has none; Drake filters the bodies a joint connects in both).
"""

from __future__ import annotations

from rolldrake.analysis.grasp import Grasp
from rolldrake.simulation.plant.generated_hand import LinkLayout, finger_layout, pad_friction
from rolldrake.simulation.plant.hand_design import FingerDesign, GeneratedHand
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


def _inertial(lk: LinkLayout) -> list[str]:
    """The link's inertia about its centre, as `add_generated_hand` builds it."""
    ixx, iyy, izz = lk.moments
    return [
        "<inertial>",
        f"  {_pose(*lk.centre)}",
        f"  <mass>{num(lk.mass)}</mass>",
        f"  <inertia><ixx>{num(ixx)}</ixx><iyy>{num(iyy)}</iyy><izz>{num(izz)}</izz>"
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
    depth = d.thickness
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
    for k, lk in enumerate(finger_layout(d, gen.link_mass)):
        rel = None if k == 0 else f"link{k}"  # link 1 in the model frame, joint 1 at zero joint angle
        body = [f'<link name="{lk.name}">', "  " + _pose(*lk.pose, relative_to=rel)]
        body += ["  " + line for line in _inertial(lk)]
        for name, centre, size, color in lk.visuals:
            body += [
                f'  <visual name="{name}">',
                f"    {_pose(*centre)}",
                f"    {_box(size)}",
                f"    {_color(color)}",
                "  </visual>",
            ]
        if lk.collision:
            body += [
                '  <collision name="pad">',
                f"    {_pose(*lk.collision[0])}",
                f"    {_box(lk.collision[1])}",
                *("    " + line for line in _proximity(contact, mu_pad)),
                "  </collision>",
            ]
        body.append("</link>")
        joint_pose = [f"  {_pose(*lk.joint_pose)}"] if lk.joint_pose else []
        lo, hi = lk.limits
        body += [
            f'<joint name="j{k + 1}" type="revolute">',
            *joint_pose,
            f"  <parent>{'world' if k == 0 else f'link{k}'}</parent>",
            f"  <child>{lk.name}</child>",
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
