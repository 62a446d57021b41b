"""pysph-edu: a teaching SPH code after Fraga Filho (CILAMCE 2016).

The compute kernels are Fortran 2008 modules (``fortran/``, shipped with the
package) behind one f2py facade; this package loads cases, runs the paper's
flowchart and compares with the references:

    case = pysph_edu.load_case("my_case.toml")       # or a bundled case: pysph-edu list
    result = pysph_edu.run(case, out_dir="out/my")   # any problem, one driver
    pysph_edu.draw(result)                           # the paper's figures, into out/my
    pysph_edu.load("out/my").plot()                  # the same, from the folder alone

The names below are loaded on first use (numpy, matplotlib and the compiled core
are not imported by ``import pysph_edu`` itself), so that the ``pysph-edu``
command answers Ctrl-C during its start-up in one line.
"""

_PUBLIC = {
    "KERNEL_IDS": "_fortran", "FortranError": "_fortran",
    "Case": "case", "CaseError": "errors", "bundled_cases": "case", "load_case": "problems",
    "run": "driver", "BlowUp": "errors", "FluidResult": "fluid.result",
    "HeatResult": "problems", "Problem": "problems.base", "Run": "results",
    "RunBase": "problems.base",
    "kernel": "kernels", "support_factor": "kernels", "plate_series": "reference",
    "load": "results", "plot": "results", "draw": "results",
    "find_pairs": "search",
}
"""Each public name and the module that defines it (``draw`` is ``results.figures``)."""

__all__ = sorted(_PUBLIC)


def __getattr__(name: str) -> object:
    import importlib  # here, not at the top: `import pysph_edu` loads nothing (the command's
    #                   launcher holds the signals from its own first line on)

    if name == "__version__":
        from .output import package_version

        return package_version()
    if name in _PUBLIC:
        if name in ("Case", "load_case"):  # the old spellings Case.load, case.run are set
            importlib.import_module(".driver", __name__)  # where their new ones live
        module = importlib.import_module(f".{_PUBLIC[name]}", __name__)
        value = getattr(module, "figures" if name == "draw" else name)
        globals()[name] = value
        return value
    try:  # a submodule: pysph_edu.problems, pysph_edu.progress, ...
        return importlib.import_module(f".{name}", __name__)
    except ModuleNotFoundError:
        raise AttributeError(f"module 'pysph_edu' has no attribute {name!r}") from None


def __dir__() -> list:
    return sorted([*globals(), *_PUBLIC, "__version__"])
