"""The grasped objects, built with the plant's API from the grasp file's
numbers: one disc per object, a cylinder of the grasp's radius and mass on a
PlanarJoint in the world x-y plane (its coordinates are the paper's x_Bi,
y_Bi, phi_Bi), colliding as a sphere of the same radius in the cylinder's
mid-plane (docs/decisions/contact-parameters.md)."""

from dataclasses import dataclass

import numpy as np
from pydrake.geometry import (
    AddCompliantHydroelasticProperties,
    AddContactMaterial,
    AddRigidHydroelasticProperties,
    Box,
    Cylinder,
    ProximityProperties,
    Sphere,
)
from pydrake.math import RigidTransform
from pydrake.multibody.plant import CoulombFriction
from pydrake.multibody.tree import PlanarJoint, SpatialInertia

from rolldrake.analysis.grasp import Grasp

#: Thickness of a disc's visual cylinder, as a fraction of its radius.
DISC_THICKNESS = 0.2
DISC_COLOR = np.array([0.2, 0.45, 0.8, 0.9])


@dataclass
class ContactParameters:
    """Compliance of every contact (scenario field `contact`): point contact
    stiffness [N/m] and Hunt-Crossley dissipation [s/m] of the objects and of
    generated pads; hydroelastic modulus [Pa] of the (compliant) objects, whose
    mesh resolution is `mesh_resolution` times their radius."""

    point_stiffness: float = 1.0e5
    hunt_crossley_dissipation: float = 10.0
    hydroelastic_modulus: float = 5.0e6
    mesh_resolution: float = 0.2


def proximity(contact: ContactParameters, mu: float, compliant_radius: float | None = None) -> ProximityProperties:
    """Proximity properties with friction mu (static = dynamic); compliant
    hydroelastic with the given radius' resolution, otherwise rigid."""
    props = ProximityProperties()
    AddContactMaterial(contact.hunt_crossley_dissipation, contact.point_stiffness, CoulombFriction(mu, mu), props)
    if compliant_radius is None:
        AddRigidHydroelasticProperties(props)
    else:
        AddCompliantHydroelasticProperties(
            contact.mesh_resolution * compliant_radius, contact.hydroelastic_modulus, props
        )
    return props


def add_discs(plant, grasp: Grasp, contact: ContactParameters) -> list[tuple]:
    """One disc per grasp object; returns (body, planar joint) per object.
    Their friction is the grasp's object_friction (pads are set so that the
    combined coefficient of each finger contact is the grasp's)."""
    out = []
    mu_o = object_friction(grasp)
    for o in grasp.objects:
        inst = plant.AddModelInstance(f"object::{o.name}")
        length = DISC_THICKNESS * o.radius
        body = plant.AddRigidBody(
            o.name, inst, SpatialInertia.SolidCylinderWithMass(o.mass, o.radius, length, [0.0, 0.0, 1.0])
        )
        joint = plant.AddJoint(PlanarJoint(f"{o.name}_planar", plant.world_frame(), body.body_frame()))
        plant.RegisterCollisionGeometry(
            body, RigidTransform(), Sphere(o.radius), "rim", proximity(contact, mu_o, o.radius)
        )
        plant.RegisterVisualGeometry(body, RigidTransform(), Cylinder(o.radius, length), "disc_visual", DISC_COLOR)
        spoke = RigidTransform([0.5 * o.radius, 0.0, 0.5 * length + 0.01 * o.radius])
        plant.RegisterVisualGeometry(
            body, spoke, Box(o.radius, 0.1 * o.radius, 0.02 * o.radius), "spoke_visual", [0.95, 0.95, 0.95, 1.0]
        )
        out.append((body, joint))
    return out


def object_friction(grasp: Grasp) -> float:
    """The objects' own coefficient: the grasp's object_friction (it is the
    coefficient between objects; with no object contact, the first finger's)."""
    return grasp.object_contacts[0].friction if grasp.object_contacts else grasp.finger_contacts[0].friction


def combined_friction(mu_a: float, mu_b: float) -> float:
    """Drake's combination of two geometries' coefficients, 2 a b / (a + b)."""
    return 2.0 * mu_a * mu_b / (mu_a + mu_b)


def pad_friction_for(mu_contact: float, mu_object: float) -> float:
    """The pad coefficient whose combination with the object's gives mu_contact
    (needs mu_contact < 2 mu_object)."""
    return mu_contact * mu_object / (2.0 * mu_object - mu_contact)
