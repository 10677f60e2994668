"""Contact geometry of Paper D's load transfer coefficients: output contacts, their numbers 1-3, Fig. 3 models.

Angles are in degrees throughout.  The signed angle phi of an output contact is
measured from "straight on" (the incoming branch vector carried on through the
disk) and is positive clockwise, i.e. to the right of a traveller moving along
the incoming direction.  Looking at the page with the input coming down from the
top, clockwise (phi > 0) is the page's left (-x) and phi < 0 the page's right (+x);
so ``branch_chain``'s branch 1 ("left" on the page) has phi = +theta1.  The
contact angle of Paper D (Fig. 2) is theta = |phi|.

Numbering rule (Paper D, Fig. 3; eq. 2): the transmitting contacts (theta < 90)
are numbered in order of increasing phi.  Three of them are 1, 2, 3 (four-contact
model, Fig. 3b); two are 1, 2 with theta3 = 90 (three-contact model, Fig. 3d, which
the text defines by theta3 = 90); one is 2 with theta1 = theta3 = 90 (two-contact
model, Fig. 3c; the chain's C2(90, 0, 90)).  Why not "the one nearer straight on is
2": Fig. 4 plots C2 of the three-contact model against theta2 from 0 to 90 at
theta1 = 30, so contact 2 is not always the nearer one; and the rule
C1(theta1, theta2, 90) = C2(theta2, theta1, 90) is the mirror image swapping which
of the two is called 1, so either order gives the same loads from a table that
obeys it (Paper D, line 794).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from granwave.analysis.fabric import touching_pairs
from granwave.assembly.core import Assembly
from granwave.assembly.lattices import DIAMETER, THICKNESS, _build

# Contacts this close to 90 degrees count as 90 (do not transmit): float rounding
# of lattice positions must not turn a square packing's side contact into an output.
ANGLE_TOL_DEG = 1e-6
# Equal disks on one centre touch at 60 degrees apart and overlap below that.
MIN_SEPARATION_DEG = 60.0


@dataclass(frozen=True)
class OutputContact:
    """One contact of a disk other than its input contact.

    ``neighbour`` is the touching disk's id; ``phi_deg`` the signed angle from
    straight on (degrees, positive clockwise = traveller's right); ``theta_deg`` =
    |phi|, Paper D's contact angle (Fig. 2).
    """

    neighbour: int
    phi_deg: float
    theta_deg: float


def output_contacts(assembly: Assembly, disk: int, input_neighbour: int, tol: float = 1e-6) -> list[OutputContact]:
    """All contacts of ``disk`` except the one with ``input_neighbour`` (ids), sorted by phi.

    Contacts are fabric's touching pairs (gap below ``tol`` times the radii sum).
    """
    k, e = assembly.index_of([disk, input_neighbour])
    neighbours = []
    for i, j in touching_pairs(assembly, tol):
        if k in (i, j):
            neighbours.append(j if i == k else i)
    if e not in neighbours:
        raise ValueError(f"output_contacts: disk {input_neighbour} does not touch disk {disk}, so it cannot be "
                         "the input contact; pass a touching neighbour")
    u = assembly.positions[k] - assembly.positions[e]
    out = []
    for m in neighbours:
        if m == e:
            continue
        w = assembly.positions[m] - assembly.positions[k]
        # minus: atan2 of (cross, dot) is counter-clockwise positive, phi is clockwise positive
        phi = -float(np.degrees(np.arctan2(u[0] * w[1] - u[1] * w[0], u @ w))) + 0.0  # + 0.0: no -0.0
        out.append(OutputContact(int(assembly.ids[m]), phi, abs(phi)))
    return sorted(out, key=lambda c: c.phi_deg)


def transmitting(contacts: list[OutputContact]) -> list[OutputContact]:
    """The contacts that can pass the signal on: theta < 90 degrees (Paper D, line 772; ref. [19])."""
    return [c for c in contacts if c.theta_deg < 90.0 - ANGLE_TOL_DEG]


def numbering(contacts: list[OutputContact]) -> dict[int, OutputContact]:
    """Paper D's contact numbers {1, 2, 3} for the transmitting ones of ``contacts`` (rule: module docstring)."""
    tr = sorted(transmitting(contacts), key=lambda c: c.phi_deg)
    if len(tr) > 3:
        raise ValueError(f"numbering: {len(tr)} contacts with theta < 90 degrees "
                         f"({', '.join(f'{c.phi_deg:.1f}' for c in tr)}); Paper D's models have at most 3")
    numbers = {0: [], 1: [2], 2: [1, 2], 3: [1, 2, 3]}[len(tr)]
    return dict(zip(numbers, tr))


def model_angles(numbered: dict[int, OutputContact]) -> tuple[float, float, float]:
    """(theta1, theta2, theta3) in degrees of a numbered disk, 90 for an absent contact (Paper D, eq. 2)."""
    return tuple(numbered[n].theta_deg if n in numbered else 90.0 for n in (1, 2, 3))


def _model(name: str, phis: dict[int, float], n_in: int, n_out: int, diameter: float, thickness: float,
           material) -> Assembly:
    """Test disk T, an input chain above it and one straight chain per output leaving T at ``phis`` (degrees)."""
    if n_in < 1 or n_out < 1:
        raise ValueError(f"{name}: n_in = {n_in}, n_out = {n_out}; each chain needs at least 1 disk")
    for j, phi in phis.items():
        if not 0.0 <= abs(phi) <= 90.0:
            raise ValueError(f"{name}: theta{j} = {abs(phi)} degrees must lie in [0, 90]")
    order = sorted(phis, key=phis.get)
    if order != sorted(phis):
        raise ValueError(f"{name}: the outputs would lie in the order {order} by phi "
                         f"({', '.join(f'phi{j} = {p:g}' for j, p in phis.items())} degrees), but Paper D numbers "
                         "them 1, 2, 3 clockwise (the numbering rule); swap the angles or flip side2")
    # the input chain arrives from above: seen from T it lies at phi = 180
    dirs = {"the input chain": 180.0} | {f"output {j}": phi for j, phi in phis.items()}
    names = list(dirs)
    for a in range(len(names)):
        for b in range(a + 1, len(names)):
            gap = abs(dirs[names[a]] - dirs[names[b]]) % 360.0
            gap = min(gap, 360.0 - gap)
            if gap < MIN_SEPARATION_DEG - 1e-9:
                angles = ", ".join(f"theta{j} = {abs(p):g}" for j, p in phis.items())
                raise ValueError(f"{name}({angles} degrees): {names[a]} and {names[b]} leave the test disk only "
                                 f"{gap:g} degrees apart, so their first disks would overlap; two equal disks on "
                                 f"one centre need at least {MIN_SEPARATION_DEG:g} degrees between them")
    d = diameter
    pos = [(0.0, -k * d) for k in range(n_in + 1)]  # charge disk at y = 0, T last
    t = n_in
    tags = {"test": [t], "input": [t - 1, t], "input_disks": list(range(t + 1))}
    for j, phi in phis.items():
        p = np.radians(phi)
        # clockwise from straight down (0, -1) by phi: towards -x for phi > 0
        u = np.array([-np.sin(p), -np.cos(p)])
        start = len(pos)
        pos += [tuple(np.array(pos[t]) + (k + 1) * d * u) for k in range(n_out)]
        tags[f"output{j}_disks"] = [t] + list(range(start, start + n_out))
        tags[f"output{j}"] = [t, start]
    a = _build(np.array(pos), d, thickness, material, 0)
    a.tags.update(tags)
    return a


def _side(name: str, side2: int) -> float:
    if side2 not in (1, -1):
        raise ValueError(f"{name}: side2 = {side2!r}; give +1 (contact 2 clockwise of straight on) or -1")
    return float(side2)


def two_contact_model(theta2: float, n_in: int = 4, n_out: int = 4, diameter: float = DIAMETER,
                      thickness: float = THICKNESS, material=None) -> Assembly:
    """Paper D, Fig. 3c: one output at theta2 degrees (clockwise of straight on); theta1 = theta3 = 90.

    Disks ``0 .. n_in - 1`` are the input chain (charge on 0, at y = 0), ``n_in`` the
    test disk T.  Tags: ``charge``, ``test``, ``input`` (last input disk, T),
    ``output2`` (T, first output disk) and the lists ``input_disks`` (ending with T)
    and ``output2_disks`` (starting with T), as ``branch_chain`` tags its stem and branches.
    """
    return _model("two_contact_model", {2: float(theta2)}, n_in, n_out, diameter, thickness, material)


def three_contact_model(theta1: float, theta2: float, side2: int = 1, n_in: int = 4, n_out: int = 4,
                        diameter: float = DIAMETER, thickness: float = THICKNESS, material=None) -> Assembly:
    """Paper D, Fig. 3d: outputs 1 and 2 at theta1 and theta2 degrees; theta3 = 90.

    Contact 1 lies anticlockwise of straight on (phi1 = -theta1), contact 2 on the
    ``side2`` side (phi2 = side2 * theta2, which must stay clockwise of phi1).
    Mirror images need no builder of their own: by C1(t1, t2, 90) = C2(t2, t1, 90)
    they are these models with the angles swapped.  Tags as ``two_contact_model``
    plus ``output1`` and ``output1_disks``.
    """
    s = _side("three_contact_model", side2)
    phis = {1: -float(theta1), 2: s * float(theta2)}
    return _model("three_contact_model", phis, n_in, n_out, diameter, thickness, material)


def four_contact_model(theta1: float, theta2: float, theta3: float, side2: int = 1, n_in: int = 4, n_out: int = 4,
                       diameter: float = DIAMETER, thickness: float = THICKNESS, material=None) -> Assembly:
    """Paper D, Fig. 3b: outputs 1, 2, 3 at theta1, theta2, theta3 degrees.

    phi1 = -theta1 (anticlockwise), phi3 = +theta3 (clockwise), phi2 = side2 * theta2 between
    them; three outputs below 90 degrees and 60 apart always put 1 and 3 on opposite sides.
    Tags as ``two_contact_model`` plus ``output1``, ``output3`` and their ``*_disks``.
    """
    s = _side("four_contact_model", side2)
    phis = {1: -float(theta1), 2: s * float(theta2), 3: float(theta3)}
    return _model("four_contact_model", phis, n_in, n_out, diameter, thickness, material)
