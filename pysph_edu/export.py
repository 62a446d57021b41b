"""Carry a case over to a research code: ``pysph-edu export CASE --to pysph FILE.py``.

The file is a PySPH 1.0b2 ``Application`` with the case's geometry, lattice and spacing,
kernel and h, rho0, c0, gamma, the artificial viscosity and gravity. It uses PySPH's WCSPH
scheme, the closest PySPH has to this code's fluid loop; its docstring says what differs.
Run it with ``pysph run FILE.py`` or ``python FILE.py`` (and PySPH's ``--openmp`` or MPI).
"""

from __future__ import annotations

import math
import re
from collections.abc import Sequence
from pathlib import Path
from typing import Any

from .case import Case, CaseError
from .kernels import support_factor
from .output import package_version, write_text

PYSPH_KERNELS = {"cubic_spline": "CubicSpline", "wendland_quintic": "WendlandQuintic",
                 "quintic_spline": "QuinticSpline"}
"""pysph-edu's kernels that PySPH has under the same definition (support 2h, 2h, 3h)."""

MOST_OUTPUT_TIMES = 10_000
"""The most output times an exported file asks PySPH for (output.interval against t_end)."""



def supported(names: Sequence[str]) -> str:
    """What can be exported, in words: the problems ``names`` (those of the registry whose
    ``exports`` say so) with the settings :func:`check_exportable` asks for."""
    return (f"the problems {', '.join(names)} with numerics.pressure = 'full', type II walls, "
            "kernels " + ", ".join(PYSPH_KERNELS))


_CODE = '''import os

import numpy as np

from pysph.base.kernels import @KERNEL@
from pysph.base.utils import get_particle_array
from pysph.solver.application import Application
from pysph.sph.integrator import PECIntegrator
from pysph.sph.scheme import WCSPHScheme

@CONSTANTS@
LAYERS = @LAYERS@
OUTPUT_AT = @TIMES@


def lattice(nx, ny, x0=0.0, y0=0.0):
    """Cell centres of an nx by ny lattice of spacing DX from (x0, y0)."""
    xs = x0 + (np.arange(nx) + 0.5) * DX
    ys = y0 + (np.arange(ny) + 0.5) * DX
    xx, yy = np.meshgrid(xs, ys, indexing="xy")
    return xx.ravel(), yy.ravel()


class Exported(Application):

    def create_scheme(self):
        return WCSPHScheme(["fluid"], ["boundary"], dim=2, rho0=RHO0, c0=C0, h0=H, hdx=HDX,
                           gamma=GAMMA, gy=-G, alpha=ALPHA, beta=BETA, nu=0.0,
                           delta_sph=DELTA > 0, delta=DELTA)

    def configure_scheme(self):
        self.scheme.configure_solver(kernel=@KERNEL@(dim=2),
                                     integrator_cls=PECIntegrator, tf=T_END,
                                     dt=COURANT * H / C0, adaptive_timestep=True,
                                     output_at_times=OUTPUT_AT, pfreq=100000)

    def create_particles(self):
        nx, ny = round(COLUMN_WIDTH / DX), round(COLUMN_HEIGHT / DX)
        xf, yf = lattice(nx, ny)
        p_hyd = RHO0 * G * (COLUMN_HEIGHT - yf)
        rho = RHO0 * (1.0 + p_hyd / B) ** (1.0 / GAMMA)
        nw, nh = round(TANK_WIDTH / DX), round(TANK_HEIGHT / DX)
        xb, yb = lattice(nw + 2 * LAYERS, LAYERS, -LAYERS * DX, -LAYERS * DX)  # the floor
        xl, yl = lattice(LAYERS, nh, -LAYERS * DX, 0.0)                         # left wall
        xr, yr = lattice(LAYERS, nh, TANK_WIDTH, 0.0)                           # right wall
        xw, yw = np.concatenate([xb, xl, xr]), np.concatenate([yb, yl, yr])
        fluid = get_particle_array(name="fluid", x=xf, y=yf, h=H, m=rho * DX * DX, rho=rho)
        boundary = get_particle_array(name="boundary", x=xw, y=yw, h=H, m=RHO0 * DX * DX,
                                      rho=RHO0)
        self.scheme.setup_properties([fluid, boundary])
        return [fluid, boundary]

    def post_process(self, info_fname):
        self.read_info(info_fname)
        from pysph.solver.utils import iter_output
        t, front = [], []
        for data, fluid in iter_output(self.output_files, "fluid"):
            x = np.sort(fluid.get("x"))
            gaps = np.nonzero(np.diff(x) > 2.0 * DX)[0]
            t.append(data["t"])
            front.append((x[gaps[0]] if gaps.size else x[-1]) + 0.5 * DX)
        np.savez(os.path.join(self.output_dir, "front.npz"), t=np.array(t),
                 front=np.array(front))


if __name__ == "__main__":
    app = Exported()
    app.run()
    app.post_process(app.info_filename)
'''
"""The code of the exported application; @KERNEL@, @CONSTANTS@, @LAYERS@ and @TIMES@ are the
case's."""


def check_exportable(case: Case) -> None:
    """Refuse, in one line, a case that PySPH's WCSPH scheme cannot reproduce."""
    n, src = case.numerics, case.source
    if n.pressure != "full":
        raise CaseError(f"{src}: export --to pysph: numerics.pressure = {n.pressure!r}: PySPH "
                        "has no modified pressure; supported: 'full'")
    if n.boundary != "type2":
        raise CaseError(f"{src}: export --to pysph: numerics.boundary = {n.boundary!r}: "
                        "supported: 'type2' (PySPH's boundary particles)")
    if n.kernel not in PYSPH_KERNELS:
        raise CaseError(f"{src}: export --to pysph: numerics.kernel = {n.kernel!r}: supported: "
                        + ", ".join(PYSPH_KERNELS))


def pysph_application(case: Case, cst: Any) -> str:
    """The text of the PySPH file for a tank's ``case``, with its constants ``cst`` (h, c0, B:
    :func:`pysph_edu.fluid.constants`)."""
    check_exportable(case)
    g, p, n, r = case.geometry, case.physics, case.numerics, case.routines
    step = case.output.interval  # the front's history: a snapshot every output.interval
    count = n.t_end / step + 1  # counted before the list is made: it may be astronomically long
    if not count <= MOST_OUTPUT_TIMES:
        raise CaseError(f"{case.source}: export --to pysph: output.interval = {step!r} s to "
                        f"t_end = {n.t_end!r} s asks PySPH for {count:.3g} outputs (at most "
                        f"{MOST_OUTPUT_TIMES:,}); give a larger output.interval")
    times = [round(k * step, 12) for k in range(int(count))]
    hdx = n.support_radius / support_factor(n.kernel)  # h in dx
    values = {
        "DX": g.dx, "HDX": hdx, "H": cst.h, "RHO0": p.rho0, "C0": cst.c0,
        "GAMMA": p.gamma, "B": cst.b, "ALPHA": n.av_alpha if r.artificial_viscosity else 0.0,
        "BETA": n.av_beta if r.artificial_viscosity else 0.0,
        "G": p.gravity if r.external_forces else 0.0, "NU": p.viscosity,
        "COURANT": n.courant, "T_END": n.t_end, "COLUMN_WIDTH": g.column_width,
        "COLUMN_HEIGHT": g.column_height, "TANK_WIDTH": g.tank_width,
        "TANK_HEIGHT": g.tank_height,
        "DELTA": n.diffusion_delta if r.density_diffusion else 0.0,
    }
    values["DESCRIPTION"] = case.case.description
    # every value of the case enters the file through repr(): a literal, never code
    constants_text = "\n".join(f"{k} = {v!r}" for k, v in values.items())
    off = "" if r.density_diffusion else " (off here)"
    doc = f'''{case.name}: the pysph-edu case (its description is DESCRIPTION below)

Exported by pysph-edu {package_version()} for PySPH 1.0b2:
    pysph-edu export {case.name} --to pysph  (the case as resolved, --set values included)
Run it with `python this_file.py` or `pysph run this_file.py` (PySPH's options: --openmp,
--tf, ...; MPI with mpirun). The front, as pysph-edu measures it (the far edge of the
connected water, dx/2 beyond the last particle), is written to <output dir>/front.npz.

The same as pysph-edu: the geometry, the lattice of the column (particles at
((i + 1/2) dx, (j + 1/2) dx), hydrostatic density by the inverse of Eq. (8)), dx, the
{n.kernel} kernel and h = {hdx} dx, rho0, c0, gamma, the artificial viscosity
(alpha = {values["ALPHA"]}, beta = {values["BETA"]}) and gravity.

What differs (PySPH's WCSPH scheme is the closest it has):
- walls: PySPH's boundary particles take part in the continuity equation (dynamic
  boundaries), where pysph-edu's type II walls take the fluid's pressure (Adami et al. 2012);
  the {math_layers(case)} wall layers and their lattice are the same;
- density diffusion: PySPH's delta-SPH (Marrone et al. 2011, delta = {values["DELTA"]}),
  where pysph-edu takes the hydrostatic part out (Fourtakas et al. 2019){off};
- time integration: PySPH's predictor-corrector (PECIntegrator) with its adaptive step,
  where pysph-edu uses the {n.integrator} with the CFL step of courant = {n.courant!r}.
'''
    fills = {"@KERNEL@": PYSPH_KERNELS[n.kernel], "@CONSTANTS@": constants_text,
             "@LAYERS@": str(math_layers(case)), "@TIMES@": repr(times)}
    # one pass over the template: a placeholder inside a filled value (the description is in
    # the constants) stays as it is written
    code = re.sub(r"@[A-Z]+@", lambda m: fills.get(m.group(0), m.group(0)), _CODE)
    text = _docstring(doc) + "\n\n" + code
    try:
        compile(text, "<export>", "exec")
    except (SyntaxError, ValueError) as err:  # never written: a file that does not parse
        raise CaseError(f"{case.source}: export --to pysph: the generated file does not "
                        f"compile ({err}); please report this") from None
    return text


def _docstring(text: str) -> str:
    """``text`` as the module's docstring: triple-quoted when that reads it back exactly,
    else as its repr (a string literal either way)."""
    if '"""' in text or "\\" in text or text.endswith('"') or \
            not all(c.isprintable() or c == "\n" for c in text):
        return repr(text)
    return f'"""{text}"""'


def math_layers(case: Case) -> int:
    """Wall layers of a type II tank: as many as the support reaches (tank.build_tank)."""
    return math.ceil(case.numerics.support_radius - 1e-9)


def export(case: Case, to: str, path: str | Path, overwrite: bool = False) -> Path:
    """Write ``case`` for the research code ``to`` (``pysph``) at ``path``: a new file, or
    an existing one with ``overwrite`` (never the case file itself); written atomically."""
    if to != "pysph":
        raise CaseError(f"export --to {to!r}: allowed: pysph")
    path = Path(path)
    if path.suffix != ".py":
        raise CaseError(f"export: {path}: the file to write must end in .py")
    source = Path(case.source)
    if path.exists() and source.exists() and path.resolve() == source.resolve():
        raise CaseError(f"export: {path} is the case file itself; give another file")
    if path.is_dir() or path.is_symlink():
        raise CaseError(f"export: {path} is a folder or a link; give a file name")
    if path.exists() and not overwrite:
        raise CaseError(f"export: {path} exists; give another file, or --overwrite to "
                        "replace it")
    if to not in getattr(case.problem, "exports", ()):  # a problem that can be carried over
        raise CaseError(f"{case.source}: export --to {to}: the {case.case.problem} problem is "
                        "not supported (pysph-edu export --list: what is)")
    text = case.problem.export_text(case, to)
    write_text(path, text)
    return path
