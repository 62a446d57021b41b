project(
  'pysph-edu',
  'c', 'fortran',
  version: '0.1.0',
  license: 'MIT',
  meson_version: '>= 1.1.0',
  default_options: ['buildtype=release', 'warning_level=1', 'b_ndebug=if-release'],
)

# `-Dchecked=true` builds the Fortran with run-time checks (array bounds,
# floating-point traps) for the test suite; the default build is optimised.
fc = meson.get_compiler('fortran')
fortran_args = ['-fno-range-check']
if get_option('checked')
  fortran_args += ['-O0', '-g', '-fcheck=all', '-ffpe-trap=invalid,zero,overflow', '-fbacktrace']
else
  # Position-independent code (needed for the extension module) would let the
  # dynamic linker replace any public routine, so the compiler would not inline
  # the kernel into the pair loops; nothing here is ever replaced: say so.
  fortran_args += ['-funroll-loops', '-fno-semantic-interposition']
  # The instruction set: portable by default (x86-64-v2: SSE4.2, every x86-64 processor
  # since about 2009); `-Dmarch=native` (or x86-64-v3, ...) for the machine at hand.
  # Without FMA (v2) the two loop forms of sph_momentum give the same numbers to the last
  # bit; with FMA the compiler may contract them differently (still within 1e-12).
  if get_option('march') != ''
    fortran_args += ['-march=' + get_option('march')]
  endif
endif
# sqrt and the like need not set errno: the loops then keep them inline
fortran_args += ['-fno-math-errno']
add_project_arguments(fc.get_supported_arguments(fortran_args), language: 'fortran')
# Link-time optimisation: each equation is a function of one pair in the module of its
# stage (sph_density, sph_forces, ...), and the loops of sph_momentum call them across
# modules; only at link time can the compiler inline them into those loops.
if get_option('lto') and not get_option('checked')
  add_project_arguments('-flto=auto', language: ['c', 'fortran'])
  add_project_link_arguments('-flto=auto', language: ['c', 'fortran'])
endif

py = import('python').find_installation(pure: false)
py_dep = py.dependency()

# numpy's and f2py's headers. Meson refuses absolute include paths inside the
# source tree (a virtual environment in .venv puts numpy there), so those are
# given relative to it.
numpy_where = '''
import os, sys
import numpy, numpy.f2py
src = os.path.realpath(sys.argv[1])
for d in (numpy.get_include(), numpy.f2py.get_include()):
    d = os.path.realpath(d)
    print(os.path.relpath(d, src) if d.startswith(src + os.sep) else d)
'''
numpy_dirs = run_command(py, ['-c', numpy_where, meson.current_source_dir()],
                         check: true).stdout().strip().split('\n')
incdir_numpy = numpy_dirs[0]
incdir_f2py = numpy_dirs[1]
np_inc = include_directories(incdir_numpy, incdir_f2py)

# The core modules, one per stage of the paper's flowchart (Fig. 8).
core_sources = files(
  'fortran/sph_kinds.f90',
  'fortran/sph_status.f90',
  'fortran/sph_periodic.f90',
  'fortran/sph_kernels.f90',
  'fortran/sph_search.f90',
  'fortran/sph_mirror.f90',
  'fortran/sph_eos.f90',
  'fortran/sph_boundaries.f90',
  'fortran/sph_gate.f90',
  'fortran/sph_density.f90',
  'fortran/sph_corrections.f90',
  'fortran/sph_forces.f90',
  'fortran/sph_external.f90',
  'fortran/sph_heat.f90',
  'fortran/sph_terms.f90',
  'fortran/sph_accuracy.f90',
  'fortran/sph_setup.f90',
  'fortran/sph_budget.f90',
  'fortran/sph_shifting.f90',
  'fortran/sph_integration.f90',
  'fortran/sph_momentum.f90',
  'fortran/sph_loops.f90',
  'fortran/sph_checks.f90',
)
# OpenMP: the fused pass of sph_momentum runs its pairs on the threads (OMP_NUM_THREADS);
# without a compiler that has it, the same code builds serial (its directives are comments).
omp = dependency('openmp', language: 'fortran', required: get_option('openmp'))
core_lib = static_library('sph_core', core_sources, pic: true, dependencies: omp)

# f2py reads the two facades alone (the package's routines, and the tests' in
# sph_testing) and generates one C wrapper for both.
facade = files('fortran/sph_facade.f90', 'fortran/sph_testing.f90')
f2cmap = files('.f2py_f2cmap')
core_wrapper = custom_target(
  'core_wrapper',
  input: facade,
  output: ['_coremodule.c', '_core-f2pywrappers2.f90'],
  command: [py, '-m', 'numpy.f2py', '@INPUT@', '-m', '_core', '--lower',
            '--f2cmap', f2cmap, '--build-dir', '@OUTDIR@'],
)

py.extension_module(
  '_core',
  [facade, core_wrapper, incdir_f2py / 'fortranobject.c'],
  include_directories: np_inc,
  link_with: core_lib,
  dependencies: [py_dep, omp],
  install: true,
  subdir: 'pysph_edu',
)

py.install_sources(
  files(
    'pysph_edu/__init__.py',
    'pysph_edu/__main__.py',
    'pysph_edu/_fortran.py',
    'pysph_edu/_launch.py',
    'pysph_edu/case.py',
    'pysph_edu/case_files.py',
    'pysph_edu/cli.py',
    'pysph_edu/commands.py',
    'pysph_edu/driver.py',
    'pysph_edu/engine.py',
    'pysph_edu/errors.py',
    'pysph_edu/experiments.py',
    'pysph_edu/explain.py',
    'pysph_edu/export.py',
    'pysph_edu/figures.py',
    'pysph_edu/integrators.py',
    'pysph_edu/kernels.py',
    'pysph_edu/output.py',
    'pysph_edu/paths.py',
    'pysph_edu/plotting.py',
    'pysph_edu/plotting_fluid.py',
    'pysph_edu/progress.py',
    'pysph_edu/reading.py',
    'pysph_edu/reference.py',
    'pysph_edu/report.py',
    'pysph_edu/results.py',
    'pysph_edu/search.py',
    'pysph_edu/study.py',
    'pysph_edu/sweep.py',
    'pysph_edu/uncertainty.py',
  ),
  subdir: 'pysph_edu',
)
# The problems, the fluid's parts, their data, the bundled cases and sweeps are folders,
# installed whole (a new problem is its module and its case file, with nothing to list
# here); the cases and the Fortran sources travel with the package, so that
# `pysph-edu run CASE` works anywhere and a student can read the code.
foreach folder : ['pysph_edu/problems', 'pysph_edu/fluid', 'pysph_edu/data', 'cases', 'sweeps']
  install_subdir(folder, install_dir: py.get_install_dir() / 'pysph_edu',
                 exclude_directories: '__pycache__')
endforeach
# sph_pass_block.inc: the body of sph_momentum's pass_block_1d, _2d and _3d (an INCLUDE)
py.install_sources(core_sources + facade + files('fortran/sph_pass_block.inc'),
                   subdir: 'pysph_edu/fortran')
