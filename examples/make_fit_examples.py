"""Make the example inputs of `granwave fit-contact` and `granwave fit-image` (run from the repository root).

fringes_400N.csv -- 30 fringe orders (x_m, z_m, N) around one contact of two Homalite 100 disks
                    (radius 12.7 mm, 6.35 mm thick) under a 400 N normal load, no tangential load.
disk_four_contacts.png -- a dark-field image (radius 50 px) of one such disk under four balanced contact
                    forces; disk_four_contacts.txt gives the centre, the contact points and the true forces.

    granwave fit-contact examples/fringes_400N.csv --radius "12.7 mm"
    granwave fit-image examples/disk_four_contacts.png --centre 51.5,51.5 --radius-px 50 \
        --contacts "99.27,36.72;30.69,6.04;6.66,73.63;65.68,99.45"
"""

from pathlib import Path

import numpy as np
from matplotlib import pyplot as plt

from granwave import materials as mat
from granwave.photoelastic import contact, disk, fit, inversion

H = mat.HOMALITE_100
R, T = 0.0127, 6.35e-3
HERE = Path(__file__).parent


def fringes(normal: float = 400.0) -> Path:
    delta = contact.delta(R, R, H.youngs_modulus, H.poisson_ratio, H.youngs_modulus, H.poisson_ratio)
    b = contact.half_length(normal, delta, T)
    ang = np.linspace(0.2, np.pi - 0.2, 30)
    x, z = 3 * b * np.cos(ang), 3 * b * np.sin(ang)
    n = fit.model(x, z, b, 0.0, delta, T, H.fringe_value)
    p = HERE / "fringes_400N.csv"
    np.savetxt(p, np.column_stack([x, z, n]), delimiter=",", header="x_m,z_m,N", comments="", fmt="%.9g")
    return p


def image(radius_px: float = 50.0) -> Path:
    ang = np.array([0.3, 2.0, 3.6, 5.0])
    fn, ft = disk.balanced(ang, [300.0, 250.0, 280.0, 0.0], [40.0, -30.0, 0.0, 0.0])
    d = inversion.synthetic_image(radius_px, ang, fn, ft, px_per_m=radius_px / R, thickness=T,
                                  fringe_value=H.fringe_value, youngs=H.youngs_modulus, poisson=H.poisson_ratio)
    p = HERE / "disk_four_contacts.png"
    plt.imsave(p, d.image, cmap="gray", vmin=0, vmax=1)
    c = d.centre_px
    pts = ";".join(f"{c[0] + radius_px * np.cos(a):.2f},{c[1] - radius_px * np.sin(a):.2f}" for a in ang)
    (HERE / "disk_four_contacts.txt").write_text(
        f"centre {c[0]},{c[1]}\nradius_px {radius_px:g}\ncontacts {pts}\n"
        f"normal_N {','.join(f'{v:.6g}' for v in fn)}\ntangential_N {','.join(f'{v:.6g}' for v in ft)}\n")
    return p


if __name__ == "__main__":
    print(fringes(), image())
