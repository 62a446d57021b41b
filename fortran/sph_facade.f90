!> The thin facade over the core modules: the routines the package calls (f2py reads this
!> file and sph_testing.f90, the test-only routines, and nothing else).
!>
!> Explicit-shape arrays with their sizes as arguments, intrinsic types only,
!> no module state, `intent` on every argument. An array the core updates is
!> `intent(inout)`: updated in place, not returned (f2py refuses one that is not already
!> float64 or int32 and contiguous in Fortran order). Errors come back as an integer
!> `status` (see sph_status) that the Python side turns into an exception.
!> Every routine has the name of the core routine it forwards to (the core one
!> is renamed `core_<name>` on `use`): a name read in the Python loop is the name
!> of the routine that holds the equation. Particle indices are 1-based. A fluid's
!> numbers come packed in three arrays whose slots sph_setup names: settings (integers),
!> constants (reals) and tally (what the loop carries from call to call); `tables` gives
!> their layout with sph_terms' table of the fluid's terms.
module sph_facade
  use sph_kinds, only: dp
  use sph_status, only: status_ok, status_overflow, status_bad_argument, status_no_memory, &
                        allocation_status
  use sph_checks, only: kernel_arguments, indices_in, periods_in, pairs_in, rows_in, &
                        fluid_arguments, layout_in, ordered_pairs_in
  use sph_kernels, only: core_kernel => kernel, &
                         core_support_factor => support_factor, n_kernels, &
                         core_pair_kernels => pair_kernels, &
                         core_neighbour_kernels => neighbour_kernels, &
                         core_lattice_moments => lattice_moments, &
                         core_interpolate_at_points => interpolate_at_points
  use sph_search, only: core_direct_search => direct_search, core_grid_search => grid_search, &
                        core_neighbour_lists => neighbour_lists
  use sph_mirror, only: core_mirror_temperature => mirror_temperature
  use sph_boundaries, only: core_reflect_planes => reflect_planes
  use sph_eos, only: core_tait_pressure => tait_pressure, core_tait_density => tait_density, &
                     core_tait_b => tait_b
  use sph_heat, only: core_laplacian_weights => laplacian_weights, core_laplacian => laplacian, &
                      core_temperature_rate => temperature_rate
  use sph_budget, only: core_fluid_energy => fluid_energy
  use sph_corrections, only: core_cspm_laplacian_weights => cspm_laplacian_weights, &
                             core_consistent_laplacian_weights => consistent_laplacian_weights
  use sph_integration, only: core_explicit_euler => explicit_euler, &
                             core_diffusion_dt_limit => diffusion_dt_limit, &
                             core_cfl_time_step => cfl_time_step, planes_t
  use sph_loops, only: core_plate_time_steps => plate_time_steps, &
                       core_fluid_time_steps => fluid_time_steps, kept_list
  use sph_accuracy, only: core_largest_change => largest_change
  use sph_momentum, only: core_fluid_evaluate => fluid_evaluate
  use sph_accuracy, only: core_check_fluid_state => check_fluid_state
  use sph_terms, only: table_text, n_terms
  use sph_setup, only: fluid_setup, loop_tally, setup_from, tally_from, tally_into, layout_text
  implicit none
  private
  public :: tables, build_info, threads
  public :: kernel, support_factor, lattice_moments, interpolate_at_points
  public :: direct_search, grid_search, neighbour_lists
  public :: pair_kernels, neighbour_kernels
  public :: mirror_temperature, laplacian_weights, laplacian, cspm_laplacian_weights
  public :: consistent_laplacian_weights
  public :: temperature_rate, diffusion_dt_limit, explicit_euler, largest_change
  public :: plate_time_steps
  public :: tait_b, tait_pressure, tait_density, reflect_planes
  public :: cfl_time_step, fluid_evaluate, fluid_time_steps, check_fluid_state, fluid_energy

contains

  ! ---------------------------------------------------------------- not an equation:
  ! the core's tables and the build, for the Python side (a run's record lists them last)

  !> The core's tables, for the Python side to build its own from: the kernel identifiers
  !> (sph_kernels, the first n_ids of 16 entries), their support factors, the status codes
  !> (sph_status: ok, overflow, bad argument, no memory), and as lines of text (the first
  !> `length` characters of `text`) sph_terms' table of the fluid's terms and sph_setup's
  !> slots of the packed arrays and codes.
  subroutine tables(n_ids, kernel_ids, supports, statuses, text, length)
    integer, intent(out) :: n_ids, kernel_ids(16), supports(16), statuses(4)
    character(len=32768), intent(out) :: text
    integer, intent(out) :: length
    integer :: id
    n_ids = n_kernels
    kernel_ids = 0
    supports = 0
    kernel_ids(1:n_kernels) = [(id, id = 1, n_kernels)]
    supports(1:n_kernels) = core_support_factor(kernel_ids(1:n_kernels))
    statuses = [status_ok, status_overflow, status_bad_argument, status_no_memory]
    call table_text(text, length)
    call layout_text(text, length)
  end subroutine tables

  !> The compiler and the options this extension was built with
  !> (iso_fortran_env's compiler_version and compiler_options).
  subroutine build_info(version, options)
    use, intrinsic :: iso_fortran_env, only: compiler_version, compiler_options
    character(len=4096), intent(out) :: version, options
    version = compiler_version()
    options = compiler_options()
  end subroutine build_info

  !> The OpenMP threads of the fused pass: with wanted > 0, use that many from now on
  !> (omp_set_num_threads); `used` is how many a parallel region gets (1 in a serial build).
  subroutine threads(wanted, used)
    !$ use omp_lib, only: omp_get_max_threads, omp_set_num_threads
    integer, intent(in) :: wanted
    integer, intent(out) :: used
    !$ if (wanted > 0) call omp_set_num_threads(wanted)
    used = 1
    !$ used = omp_get_max_threads()
    if (wanted < 0) used = -1
  end subroutine threads

  ! ---------------------------------------------------------------- kernels

  !> W and dW/dr of kernel `id` at n distances (sph_kernels::kernel).
  subroutine kernel(id, dim, n, r, h, w, dwdr, status)
    integer, intent(in) :: id, dim, n
    real(dp), intent(in) :: r(n), h
    real(dp), intent(out) :: w(n), dwdr(n)
    integer, intent(out) :: status
    w = 0.0_dp
    dwdr = 0.0_dp
    status = kernel_arguments(id, dim, h)
    if (status /= status_ok) return
    call core_kernel(id, dim, r, h, w, dwdr)
  end subroutine kernel

  !> Support factor k of a kernel, 0 for an unknown one (sph_kernels::support_factor).
  subroutine support_factor(id, k)
    integer, intent(in) :: id
    integer, intent(out) :: k
    k = core_support_factor(id)
  end subroutine support_factor

  !> S, M and the neighbour count of a kernel on the square lattice (sph_kernels::lattice_moments).
  subroutine lattice_moments(id, h, s, m, n_neighbours, status)
    integer, intent(in) :: id
    real(dp), intent(in) :: h
    real(dp), intent(out) :: s, m
    integer, intent(out) :: n_neighbours, status
    s = 0.0_dp
    m = 0.0_dp
    n_neighbours = 0
    status = kernel_arguments(id, 2, h)
    if (h > 20.0_dp) status = status_bad_argument  ! the lattice summed is 40 h wide
    if (status /= status_ok) return
    call core_lattice_moments(id, h, s, m, n_neighbours)
  end subroutine lattice_moments

  !> A field at probe points, Eq. (4) normalised (sph_kernels::interpolate_at_points).
  subroutine interpolate_at_points(id, dim, n_points, points, n, x, h, m, rho, a, values, &
                                   weight, status)
    integer, intent(in) :: id, dim, n_points, n
    real(dp), intent(in) :: points(dim, n_points), x(dim, n), h, m(n), rho(n), a(n)
    real(dp), intent(out) :: values(n_points), weight(n_points)
    integer, intent(out) :: status
    values = 0.0_dp
    weight = 0.0_dp
    status = kernel_arguments(id, dim, h)
    if (status /= status_ok) return
    call core_interpolate_at_points(id, h, points, x, m, rho, a, values, weight)
  end subroutine interpolate_at_points

  !> W_ab and F_ab = (1/r) dW/dr for every pair (sph_kernels::pair_kernels).
  !> The caller owns w and f (n_pairs each) and can pass the same ones every step.
  subroutine pair_kernels(id, dim, n, x, h, n_pairs, pair_i, pair_j, w, f, status)
    integer, intent(in) :: id, dim, n, n_pairs
    real(dp), intent(in) :: x(dim, n), h
    integer, intent(in) :: pair_i(n_pairs), pair_j(n_pairs)
    real(dp), intent(inout) :: w(n_pairs), f(n_pairs)
    integer, intent(out) :: status
    status = kernel_arguments(id, dim, h)
    if (status == status_ok) status = pairs_in(pair_i, pair_j, n)
    if (status /= status_ok) return
    call core_pair_kernels(id, x, h, pair_i, pair_j, w, f)
  end subroutine pair_kernels

  !> W_ab and F_ab for every neighbour entry (sph_kernels::neighbour_kernels).
  subroutine neighbour_kernels(id, dim, n, x, h, n_rows, start, n_entries, neighbour, w, f, &
                               status)
    integer, intent(in) :: id, dim, n, n_rows, n_entries
    real(dp), intent(in) :: x(dim, n), h
    integer, intent(in) :: start(n_rows + 1), neighbour(n_entries)
    real(dp), intent(out) :: w(n_entries), f(n_entries)
    integer, intent(out) :: status
    w = 0.0_dp
    f = 0.0_dp
    status = kernel_arguments(id, dim, h)
    if (status == status_ok .and. n_rows > n) status = status_bad_argument
    if (status == status_ok) status = rows_in(start, neighbour, n)
    if (status /= status_ok) return
    call core_neighbour_kernels(id, x, h, start, neighbour, w, f)
  end subroutine neighbour_kernels

  ! ---------------------------------------------------------------- search

  !> Pair list by testing every pair (sph_search::direct_search). On overflow,
  !> status = 1 and n_pairs is the size the list needs. Pairs of two particles
  !> beyond n_active (fixed walls) are left out. The caller owns pair_i and
  !> pair_j (int32, max_pairs each) and can pass the same ones every step;
  !> entries past n_pairs are left as they are. A direction with period(d) = L > 0 is
  !> periodic (pairs through the nearest image; the box at least 3 r_cut long).
  subroutine direct_search(dim, n, x, r_cut, n_active, max_pairs, pair_i, pair_j, n_pairs, status, &
                           period)
    integer, intent(in) :: dim, n, n_active, max_pairs
    real(dp), intent(in) :: x(dim, n), r_cut
    integer, intent(inout) :: pair_i(max_pairs), pair_j(max_pairs)
    integer, intent(out) :: n_pairs, status
    real(dp), intent(in) :: period(dim)  !< L per direction, 0: not periodic (the default)
    !f2py real(dp) optional, intent(in), dimension(dim), depend(dim) :: period = 0
    n_pairs = 0
    status = periods_in(period)
    if (status /= status_ok) return
    call core_direct_search(x, r_cut, pair_i, pair_j, n_pairs, status, n_active, period=period)
  end subroutine direct_search

  !> Pair list by the cell grid (sph_search::grid_search), as direct_search.
  subroutine grid_search(dim, n, x, r_cut, n_active, max_pairs, pair_i, pair_j, n_pairs, status, &
                         period)
    integer, intent(in) :: dim, n, n_active, max_pairs
    real(dp), intent(in) :: x(dim, n), r_cut
    integer, intent(inout) :: pair_i(max_pairs), pair_j(max_pairs)
    integer, intent(out) :: n_pairs, status
    real(dp), intent(in) :: period(dim)  !< L per direction, 0: not periodic (the default)
    !f2py real(dp) optional, intent(in), dimension(dim), depend(dim) :: period = 0
    n_pairs = 0
    status = periods_in(period)
    if (status /= status_ok) return
    call core_grid_search(x, r_cut, pair_i, pair_j, n_pairs, status, n_active, period=period)
  end subroutine grid_search

  !> Neighbour lists of particles 1 .. n_rows from a pair list
  !> (sph_search::neighbour_lists). On overflow, status = 1 and
  !> start(n_rows+1) - 1 is the size `neighbour` needs.
  subroutine neighbour_lists(n_pairs, pair_i, pair_j, n_rows, max_entries, start, neighbour, &
                             status)
    integer, intent(in) :: n_pairs, n_rows, max_entries
    integer, intent(in) :: pair_i(n_pairs), pair_j(n_pairs)
    integer, intent(out) :: start(n_rows + 1), neighbour(max_entries), status
    neighbour = 0
    start = 1
    status = indices_in(pair_i, huge(1))
    if (status == status_ok) status = indices_in(pair_j, huge(1))
    if (status /= status_ok) return
    call core_neighbour_lists(pair_i, pair_j, n_rows, start, neighbour, status)
  end subroutine neighbour_lists

  ! ---------------------------------------------------------------- heat plate

  !> Temperatures of type II virtual particles (sph_mirror::mirror_temperature).
  !> corner(g) = 1 marks a ghost reflected through a corner.
  subroutine mirror_temperature(n_real, t, n_ghost, mirror, t_wall, corner, t_ghost, status)
    integer, intent(in) :: n_real, n_ghost
    real(dp), intent(in) :: t(n_real), t_wall(n_ghost)
    integer, intent(in) :: mirror(n_ghost), corner(n_ghost)
    real(dp), intent(out) :: t_ghost(n_ghost)
    integer, intent(out) :: status
    t_ghost = 0.0_dp
    status = indices_in(mirror, n_real)
    if (status /= status_ok) return
    call core_mirror_temperature(t, mirror, t_wall, corner /= 0, t_ghost)
  end subroutine mirror_temperature

  !> Weights c_ab of the Laplacian of Eq. (13) (sph_heat::laplacian_weights).
  subroutine laplacian_weights(n, v, n_rows, start, n_entries, neighbour, f, c, status)
    integer, intent(in) :: n, n_rows, n_entries
    real(dp), intent(in) :: v(n), f(n_entries)
    integer, intent(in) :: start(n_rows + 1), neighbour(n_entries)
    real(dp), intent(out) :: c(n_entries)
    integer, intent(out) :: status
    c = 0.0_dp
    status = rows_in(start, neighbour, n)
    if (status /= status_ok) return
    call core_laplacian_weights(v, start, neighbour, f, c)
  end subroutine laplacian_weights

  !> Laplacian of Eq. (13) at particles 1 .. n_rows (sph_heat::laplacian).
  subroutine laplacian(n, a_field, n_rows, start, n_entries, neighbour, c, lap, status)
    integer, intent(in) :: n, n_rows, n_entries
    real(dp), intent(in) :: a_field(n), c(n_entries)
    integer, intent(in) :: start(n_rows + 1), neighbour(n_entries)
    real(dp), intent(out) :: lap(n_rows)
    integer, intent(out) :: status
    status = rows_in(start, neighbour, n)
    if (status == status_ok .and. n_rows > n) status = status_bad_argument
    if (status /= status_ok) then
      lap = 0.0_dp
      return
    end if
    call core_laplacian(a_field, start, neighbour, c, lap)
  end subroutine laplacian

  !> CSPM-corrected Laplacian weights (sph_corrections::cspm_laplacian_weights).
  subroutine cspm_laplacian_weights(dim, n, x, v, n_rows, start, n_entries, neighbour, f, c, &
                                    c_corrected, status)
    integer, intent(in) :: dim, n, n_rows, n_entries
    real(dp), intent(in) :: x(dim, n), v(n), f(n_entries), c(n_entries)
    integer, intent(in) :: start(n_rows + 1), neighbour(n_entries)
    real(dp), intent(out) :: c_corrected(n_entries)
    integer, intent(out) :: status
    c_corrected = c
    status = rows_in(start, neighbour, n)
    if (status == status_ok .and. n_rows > n) status = status_bad_argument
    if (status /= status_ok) return
    call core_cspm_laplacian_weights(x, v, start, neighbour, f, c, c_corrected, status)
  end subroutine cspm_laplacian_weights

  !> Second-order consistent Laplacian weights (sph_corrections::consistent_laplacian_weights).
  subroutine consistent_laplacian_weights(dim, n, x, v, h, n_rows, start, n_entries, neighbour, &
                                          w, c, status)
    integer, intent(in) :: dim, n, n_rows, n_entries
    real(dp), intent(in) :: x(dim, n), v(n), h, w(n_entries)
    integer, intent(in) :: start(n_rows + 1), neighbour(n_entries)
    real(dp), intent(out) :: c(n_entries)
    integer, intent(out) :: status
    c = 0.0_dp
    status = rows_in(start, neighbour, n)
    if (status == status_ok .and. (n_rows > n .or. .not. (h > 0.0_dp))) &
      status = status_bad_argument
    if (status /= status_ok) return
    call core_consistent_laplacian_weights(x, v, h, start, neighbour, w, c, status)
  end subroutine consistent_laplacian_weights

  !> dT/dt = alpha lap(T) of the n real particles (sph_heat::temperature_rate).
  subroutine temperature_rate(n, alpha, lap, dtdt)
    integer, intent(in) :: n
    real(dp), intent(in) :: alpha, lap(n)
    real(dp), intent(out) :: dtdt(n)
    call core_temperature_rate(alpha, lap, dtdt)
  end subroutine temperature_rate

  !> Largest stable explicit step (sph_integration::diffusion_dt_limit).
  subroutine diffusion_dt_limit(n_rows, alpha, start, n_entries, c, dt_max, status)
    integer, intent(in) :: n_rows, n_entries
    real(dp), intent(in) :: alpha, c(n_entries)
    integer, intent(in) :: start(n_rows + 1)
    real(dp), intent(out) :: dt_max
    integer, intent(out) :: status
    dt_max = 0.0_dp
    status = status_bad_argument
    if (start(1) /= 1 .or. start(n_rows + 1) - 1 > n_entries) return
    if (any(start(2:) < start(:n_rows))) return
    status = status_ok
    dt_max = core_diffusion_dt_limit(alpha, start, c)
  end subroutine diffusion_dt_limit

  !> q <- q + dt rate for the n values passed (sph_integration::explicit_euler): the
  !> plate's step, and the kicks and drifts of the fluid's integrators (positions
  !> and velocities passed flattened, x(dim*n_fluid)).
  subroutine explicit_euler(n, dt, rate, q)
    integer, intent(in) :: n
    real(dp), intent(in) :: dt, rate(n)
    real(dp), intent(inout) :: q(n)
    call core_explicit_euler(dt, rate, q)
  end subroutine explicit_euler

  !> Up to n_steps steps of the heat plate's loop in one call
  !> (sph_loops::plate_time_steps); with mirror_on = 0 no virtual particle is
  !> mirrored (type I, or no boundary conditions) and the ghost arrays are not read.
  subroutine plate_time_steps(n, t, n_real, n_ghost, mirror_on, mirror, t_wall, corner, n_rows, &
                              start, n_entries, neighbour, c, alpha, dt, energy, steady, eps, &
                              n_steps, steps, change, status)
    integer, intent(in) :: n, n_real, n_ghost, mirror_on, n_rows, n_entries
    real(dp), intent(inout) :: t(n)
    integer, intent(in) :: mirror(n_ghost), corner(n_ghost)
    real(dp), intent(in) :: t_wall(n_ghost)
    integer, intent(in) :: start(n_rows + 1), neighbour(n_entries)
    real(dp), intent(in) :: c(n_entries), alpha, dt, eps
    integer, intent(in) :: energy, steady, n_steps
    integer, intent(out) :: steps, status
    real(dp), intent(out) :: change
    integer :: m
    steps = 0
    change = 0.0_dp
    m = merge(n_ghost, 0, mirror_on /= 0)
    status = rows_in(start, neighbour, n)
    if (status == status_ok .and. (n_rows /= n_real .or. n_real + m > n .or. n_steps < 0)) &
      status = status_bad_argument
    if (status == status_ok .and. m > 0) status = indices_in(mirror, n_real)
    if (status /= status_ok) return
    call core_plate_time_steps(t, n_real, mirror(:m), t_wall(:m), corner(:m) /= 0, start, &
                               neighbour, c, alpha, dt, energy /= 0, steady /= 0, eps, &
                               n_steps, steps, change)
  end subroutine plate_time_steps

  !> Largest change of the last step, dt max|rate| (sph_accuracy::largest_change).
  subroutine largest_change(n, dt, rate, change)
    integer, intent(in) :: n
    real(dp), intent(in) :: dt, rate(n)
    real(dp), intent(out) :: change
    change = core_largest_change(dt, rate)
  end subroutine largest_change

  ! ---------------------------------------------------------------- fluid

  !> Steps 3 and 2, 4 to 10 at one state (sph_momentum::fluid_evaluate): the search of
  !> particles 1 .. n_searched and the rates; the tally's n_pairs and n_lj are the SPH and
  !> fluid-contour pairs found, its ran the terms evaluated.
  subroutine fluid_evaluate(dim, n, n_fluid, n_set, settings, n_const, constants, x, v, m, rho, &
                            p, dvdt, drhodt, n_tally, tally, status)
    integer, intent(in) :: dim, n, n_fluid, n_set, n_const, n_tally
    integer, intent(in) :: settings(n_set)             !< sph_setup's settings
    real(dp), intent(in) :: constants(n_const)         !< sph_setup's constants
    real(dp), intent(in) :: x(dim, n), v(dim, n)
    real(dp), intent(inout) :: m(n), rho(n), p(n), dvdt(dim, n), drhodt(n)
    real(dp), intent(inout) :: tally(n_tally)          !< sph_setup's tally
    integer, intent(out) :: status
    type(fluid_setup) :: s
    type(loop_tally) :: y
    logical :: ran(n_terms)
    status = layout_in(n_set, n_const, n_tally)
    if (status /= status_ok) return
    s = setup_from(n_fluid, settings, constants)
    status = fluid_arguments(s, dim, n)
    if (status /= status_ok) return
    y = tally_from(tally)
    call core_fluid_evaluate(s, x, v, m, rho, p, dvdt, drhodt, ran, y%n_pairs, y%n_lj, status)
    y%ran = ran
    call tally_into(y, tally)
  end subroutine fluid_evaluate

  !> Up to n_steps steps of a fluid's loop in one call (sph_loops::fluid_time_steps):
  !> `planes` are the walls as planes (a unit normal n into the fluid, then d, of n . X = d),
  !> `stepper` the integrator's state, the tally the run's counters (updated in place: why
  !> the call returned is its `stopped`, a stop code).
  !> The pair list is kept from call to call in the caller's arrays (a Verlet list searched
  !> again when the skin asks, not at every call): `list_i`, `list_j` the pairs (the SPH
  !> pairs first, the contour's at the end), `x_listed` the fluid's positions at the search
  !> (its column n_fluid + 1: the gate's lift then), `list_counts` whether the list is valid
  !> (1) and its counts: SPH pairs, contour pairs, the SPH pairs of two fluid particles,
  !> contour pairs within reach, and the size the arrays need. A caller whose particles
  !> changed otherwise than through this routine sets list_counts(1) = 0; a list that has
  !> outgrown the arrays is not kept (list_counts(1) = 0 back, the size it needs in (6)).
  subroutine fluid_time_steps(dim, n, n_fluid, n_set, settings, n_const, constants, n_planes, &
                              planes, x, v, m, rho, p, dvdt, drhodt, stepper, n_tally, tally, &
                              max_list, list_i, list_j, x_listed, list_counts, status)
    integer, intent(in) :: dim, n, n_fluid, n_set, n_const, n_planes, n_tally
    integer, intent(in) :: settings(n_set)             !< sph_setup's settings
    real(dp), intent(in) :: constants(n_const)         !< sph_setup's constants
    real(dp), intent(in) :: planes(dim + 1, n_planes)  !< normal, then offset, per plane
    real(dp), intent(inout) :: x(dim, n), v(dim, n), m(n), rho(n), p(n), dvdt(dim, n)
    real(dp), intent(inout) :: drhodt(n)
    real(dp), intent(inout) :: stepper((2 * dim + 1) * n_fluid)  !< the integrator's state
    real(dp), intent(inout) :: tally(n_tally)          !< sph_setup's tally
    integer, intent(in) :: max_list                    !< the size of the caller's list
    integer, intent(inout) :: list_i(max_list), list_j(max_list)  !< the pairs kept
    real(dp), intent(inout) :: x_listed(dim, n_fluid + 1)  !< at the search; the gate's lift
    integer, intent(inout) :: list_counts(6)           !< valid, n_near, n_far, n_inner, n_lj, size
    integer, intent(out) :: status
    type(fluid_setup) :: s
    type(loop_tally) :: y
    type(planes_t) :: walls
    type(kept_list) :: kept
    integer :: n_near, n_far, top
    status = layout_in(n_set, n_const, n_tally)
    if (status /= status_ok) return
    s = setup_from(n_fluid, settings, constants)
    status = fluid_arguments(s, dim, n)
    if (status /= status_ok) return
    ! each component by assignment: a copy, contiguous (a structure constructor given the
    ! strided row planes(dim + 1, :) keeps its stride in gfortran, which the core's
    ! contiguous arrays then read wrong)
    walls%normal = planes(1:dim, :)
    walls%offset = planes(dim + 1, :)
    walls%restitution = s%restitution
    walls%reflecting = s%reflecting
    y = tally_from(tally)
    y%ran = .false.         ! what this call evaluates, and its seconds
    y%seconds = 0.0_dp
    if (list_counts(1) /= 0) then  ! the list of the call before, checked
      n_near = list_counts(2)
      n_far = list_counts(3)
      if (n_near < 0 .or. n_far < 0 .or. n_near + n_far > max_list .or. list_counts(4) < 0 &
          .or. list_counts(4) > n_near .or. list_counts(5) < 0 .or. list_counts(5) > n_far) then
        status = status_bad_argument
        return
      end if
      status = ordered_pairs_in(list_i(:n_near), list_j(:n_near), n)
      if (status == status_ok) status = pairs_in(list_i(max_list - n_far + 1:), &
                                                 list_j(max_list - n_far + 1:), n)
      if (status /= status_ok) return
      allocate (kept%store%pair_i(max_list), kept%store%pair_j(max_list), &
                kept%store%w(max_list), kept%store%f(max_list), kept%x_listed(dim, n_fluid), &
                stat=status)
      status = allocation_status(status)
      if (status /= status_ok) return
      kept%store%pair_i(:n_near) = list_i(:n_near)
      kept%store%pair_j(:n_near) = list_j(:n_near)
      kept%store%pair_i(max_list - n_far + 1:) = list_i(max_list - n_far + 1:)
      kept%store%pair_j(max_list - n_far + 1:) = list_j(max_list - n_far + 1:)
      kept%store%n_near = n_near
      kept%store%n_far = n_far
      kept%store%n_inner = list_counts(4)
      kept%n_lj = list_counts(5)
      kept%x_listed = x_listed(:, :n_fluid)
      kept%lift_listed = x_listed(1, n_fluid + 1)
      kept%listed = .true.
    end if
    call core_fluid_time_steps(s, walls, x, v, m, rho, p, dvdt, drhodt, stepper, y, kept, status)
    call tally_into(y, tally)
    list_counts = 0
    if (.not. kept%listed) return
    ! the list for the next call, where the caller's arrays hold it
    n_near = kept%store%n_near
    n_far = kept%store%n_far
    list_counts(6) = n_near + n_far
    if (n_near + n_far > max_list) return
    top = size(kept%store%pair_i)
    list_i(:n_near) = kept%store%pair_i(:n_near)
    list_j(:n_near) = kept%store%pair_j(:n_near)
    list_i(max_list - n_far + 1:) = kept%store%pair_i(top - n_far + 1:)
    list_j(max_list - n_far + 1:) = kept%store%pair_j(top - n_far + 1:)
    x_listed(:, :n_fluid) = kept%x_listed
    x_listed(:, n_fluid + 1) = 0.0_dp
    x_listed(1, n_fluid + 1) = kept%lift_listed
    list_counts(1:5) = [1, n_near, n_far, kept%store%n_inner, kept%n_lj]
  end subroutine fluid_time_steps

  !> Stiffness B = c0^2 rho0 / gamma of Eq. (8) (sph_eos::tait_b).
  subroutine tait_b(rho0, c0, gamma, b)
    real(dp), intent(in) :: rho0, c0, gamma
    real(dp), intent(out) :: b
    b = core_tait_b(rho0, c0, gamma)
  end subroutine tait_b

  !> Pressure from density, Eq. (8) (sph_eos::tait_pressure).
  subroutine tait_pressure(n, rho, rho0, b, gamma, p)
    integer, intent(in) :: n
    real(dp), intent(in) :: rho(n), rho0, b, gamma
    real(dp), intent(out) :: p(n)
    p = core_tait_pressure(rho, rho0, b, gamma)
  end subroutine tait_pressure

  !> Density from pressure, Eq. (8) inverted (sph_eos::tait_density).
  subroutine tait_density(n, p, rho0, b, gamma, rho)
    integer, intent(in) :: n
    real(dp), intent(in) :: p(n), rho0, b, gamma
    real(dp), intent(out) :: rho(n)
    rho = core_tait_density(p, rho0, b, gamma)
  end subroutine tait_density

  !> Reflects particles off wall planes (sph_boundaries::reflect_planes).
  subroutine reflect_planes(dim, n_planes, normal, offset, restitution, n, x, v, n_bounces)
    integer, intent(in) :: dim, n_planes, n
    real(dp), intent(in) :: normal(dim, n_planes), offset(n_planes), restitution
    real(dp), intent(inout) :: x(dim, n), v(dim, n)
    integer, intent(out) :: n_bounces
    call core_reflect_planes(normal, offset, restitution, x, v, n_bounces)
  end subroutine reflect_planes

  !> Step 13 for a fluid (sph_accuracy::check_fluid_state): found = 0 when the state is
  !> sound, else what went bad and the (1-based) particle.
  subroutine check_fluid_state(dim, n_fluid, x, v, dvdt, rho, drhodt, p, box, rho0, &
                               max_deviation, found, particle)
    integer, intent(in) :: dim, n_fluid
    real(dp), intent(in) :: x(dim, n_fluid), v(dim, n_fluid), dvdt(dim, n_fluid)
    real(dp), intent(in) :: rho(n_fluid), drhodt(n_fluid), p(n_fluid), box(4), rho0
    real(dp), intent(in) :: max_deviation
    integer, intent(out) :: found, particle
    found = 0
    particle = 0
    if (dim /= 2) then
      found = -1
      return
    end if
    call core_check_fluid_state(x, v, dvdt, rho, drhodt, p, box, rho0, max_deviation, found, &
                                particle)
  end subroutine check_fluid_state

  !> CFL time step (sph_integration::cfl_time_step); limit: 1 acoustic, 2 viscous, 3 force.
  !> status is bad_argument when the step is not a finite positive number (a non-finite
  !> velocity or acceleration, or h, c0, the Courant number not positive).
  subroutine cfl_time_step(dim, n, courant, h, c0, nu, v, dvdt, dt, limit, status)
    integer, intent(in) :: dim, n
    real(dp), intent(in) :: courant, h, c0, nu, v(dim, n), dvdt(dim, n)
    real(dp), intent(out) :: dt
    integer, intent(out) :: limit, status
    status = status_ok
    call core_cfl_time_step(courant, h, c0, nu, v, dvdt, dt, limit)
    if (.not. (dt > 0.0_dp .and. dt <= huge(dt))) status = status_bad_argument
  end subroutine cfl_time_step

  !> The energy of the fluid particles 1 .. n_fluid (sph_budget::fluid_energy): kinetic,
  !> potential (in the gravity g and a central force's Omega^2) and elastic (Eq. 8's), J per
  !> metre of depth.
  subroutine fluid_energy(dim, n, n_fluid, g, x, v, m, rho, rho0, b, gamma, kinetic, potential, &
                          elastic, status, omega2)
    integer, intent(in) :: dim, n, n_fluid
    real(dp), intent(in) :: g(dim), x(dim, n), v(dim, n), m(n), rho(n), rho0, b, gamma
    real(dp), intent(out) :: kinetic, potential, elastic
    integer, intent(out) :: status
    real(dp), intent(in) :: omega2  !< Omega^2 of a central force: its potential (0: none)
    !f2py real(dp) optional, intent(in) :: omega2 = 0
    kinetic = 0.0_dp
    potential = 0.0_dp
    elastic = 0.0_dp
    status = status_ok
    if (n_fluid < 0 .or. n_fluid > n .or. .not. (rho0 > 0.0_dp) .or. &
        .not. (omega2 >= 0.0_dp)) then
      status = status_bad_argument
      return
    end if
    call core_fluid_energy(n_fluid, g, x, v, m, rho, rho0, b, gamma, kinetic, potential, elastic, &
                           omega2)
  end subroutine fluid_energy

end module sph_facade
