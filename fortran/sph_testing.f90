!> The routines the tests call one at a time (not the package's): each stage's loop of
!> the per-equation form, the walls' state, the shifting, a gate's lift and a fluid's rates
!> on a given pair list. The same rules as sph_facade (which see); f2py wraps this file
!> into the same extension, as `sph_testing`.
module sph_testing
  use, intrinsic :: iso_fortran_env, only: int64
  use sph_kinds, only: dp
  use sph_status, only: status_ok, status_bad_argument, allocation_status
  use sph_checks, only: kernel_arguments, periods_in, pairs_in, ordered_pairs_in, &
                        fluid_arguments, layout_in
  use sph_search, only: core_split_pairs => split_pairs
  use sph_boundaries, only: core_adami_wall_state => adami_wall_state
  use sph_gate, only: core_gate_lift => gate_lift
  use sph_density, only: core_summation_density => summation_density, &
                         core_continuity_rate => continuity_rate, &
                         core_shepard_density => shepard_density, &
                         core_density_diffusion_rate => density_diffusion_rate
  use sph_forces, only: core_pressure_acceleration => pressure_acceleration, &
                        core_cspm_gradient_matrices => cspm_gradient_matrices, &
                        core_pressure_acceleration_cspm => pressure_acceleration_cspm, &
                        core_morris_viscosity => morris_viscosity, &
                        core_artificial_viscosity => artificial_viscosity
  use sph_external, only: core_lennard_jones => lennard_jones
  use sph_shifting, only: core_particle_shifting => particle_shifting
  use sph_momentum, only: core_fluid_rates => fluid_rates
  use sph_terms, only: n_terms, n_budget
  use sph_setup, only: fluid_setup, loop_tally, setup_from, tally_from, tally_into, s_n_pairs, &
                       s_n_lj
  implicit none
  private
  public :: split_pairs, summation_density, shepard_density, continuity_rate
  public :: density_diffusion_rate, pressure_acceleration, cspm_gradient_matrices
  public :: pressure_acceleration_cspm, morris_viscosity, artificial_viscosity, lennard_jones
  public :: adami_wall_state, particle_shifting, gate_lift, fluid_rates

contains

  !> The pairs of two particles <= n_first first, in order, then the others
  !> (sph_search::split_pairs).
  subroutine split_pairs(n_first, n_pairs, pair_i, pair_j, n_inner, status)
    integer, intent(in) :: n_first, n_pairs
    integer, intent(inout) :: pair_i(n_pairs), pair_j(n_pairs)
    integer, intent(out) :: n_inner, status
    call core_split_pairs(n_first, pair_i, pair_j, n_inner, status)
  end subroutine split_pairs

  !> Summation density, Eq. (4) (sph_density::summation_density).
  subroutine summation_density(n, m, w_self, n_pairs, pair_i, pair_j, w, rho, status)
    integer, intent(in) :: n, n_pairs
    real(dp), intent(in) :: m(n), w_self, w(n_pairs)
    integer, intent(in) :: pair_i(n_pairs), pair_j(n_pairs)
    real(dp), intent(out) :: rho(n)
    integer, intent(out) :: status
    rho = 0.0_dp
    status = pairs_in(pair_i, pair_j, n)
    if (status /= status_ok) return
    call core_summation_density(m, w_self, pair_i, pair_j, w, rho)
  end subroutine summation_density

  !> CSPM-normalised density (sph_density::shepard_density).
  subroutine shepard_density(n, m, rho_old, w_self, n_pairs, pair_i, pair_j, w, rho, status)
    integer, intent(in) :: n, n_pairs
    real(dp), intent(in) :: m(n), rho_old(n), w_self, w(n_pairs)
    integer, intent(in) :: pair_i(n_pairs), pair_j(n_pairs)
    real(dp), intent(out) :: rho(n)
    integer, intent(out) :: status
    rho = 0.0_dp
    status = pairs_in(pair_i, pair_j, n)
    if (status /= status_ok) return
    call core_shepard_density(m, rho_old, w_self, pair_i, pair_j, w, rho, status)
  end subroutine shepard_density

  !> Continuity equation, Eq. (9) (sph_density::continuity_rate).
  subroutine continuity_rate(dim, n, m, x, v, n_pairs, pair_i, pair_j, f, drhodt, status)
    integer, intent(in) :: dim, n, n_pairs
    real(dp), intent(in) :: m(n), x(dim, n), v(dim, n), f(n_pairs)
    integer, intent(in) :: pair_i(n_pairs), pair_j(n_pairs)
    real(dp), intent(out) :: drhodt(n)
    integer, intent(out) :: status
    drhodt = 0.0_dp
    status = pairs_in(pair_i, pair_j, n)
    if (status /= status_ok) return
    call core_continuity_rate(m, x, v, pair_i, pair_j, f, drhodt)
  end subroutine continuity_rate

  !> Adds the density diffusion term to d rho/dt (sph_density::density_diffusion_rate).
  subroutine density_diffusion_rate(dim, n, n_fluid, delta, h, c0, rho0, b, gamma, g, &
                                    hydrostatic, m, rho, x, n_pairs, pair_i, pair_j, f, drhodt, &
                                    status)
    integer, intent(in) :: dim, n, n_fluid, n_pairs, hydrostatic
    real(dp), intent(in) :: delta, h, c0, rho0, b, gamma, g(dim), m(n), rho(n), x(dim, n)
    real(dp), intent(in) :: f(n_pairs)
    integer, intent(in) :: pair_i(n_pairs), pair_j(n_pairs)
    real(dp), intent(inout) :: drhodt(n)
    integer, intent(out) :: status
    status = pairs_in(pair_i, pair_j, n)
    if (status == status_ok .and. (n_fluid < 0 .or. n_fluid > n)) status = status_bad_argument
    if (status /= status_ok) return
    call core_density_diffusion_rate(n_fluid, delta, h, c0, rho0, b, gamma, g, hydrostatic /= 0, &
                                     m, rho, x, pair_i, pair_j, f, drhodt, status)
  end subroutine density_diffusion_rate

  !> Adds the symmetric pressure term, Eq. (6) (sph_forces::pressure_acceleration).
  subroutine pressure_acceleration(dim, n, m, rho, p, x, n_pairs, pair_i, pair_j, f, dvdt, status)
    integer, intent(in) :: dim, n, n_pairs
    real(dp), intent(in) :: m(n), rho(n), p(n), x(dim, n), f(n_pairs)
    integer, intent(in) :: pair_i(n_pairs), pair_j(n_pairs)
    real(dp), intent(inout) :: dvdt(dim, n)
    integer, intent(out) :: status
    status = pairs_in(pair_i, pair_j, n)
    if (status /= status_ok) return
    call core_pressure_acceleration(m, rho, p, x, pair_i, pair_j, f, dvdt, status)
  end subroutine pressure_acceleration

  !> CSPM kernel-gradient matrices (sph_forces::cspm_gradient_matrices).
  subroutine cspm_gradient_matrices(dim, n, m, rho, x, n_pairs, pair_i, pair_j, f, l_mat, status)
    integer, intent(in) :: dim, n, n_pairs
    real(dp), intent(in) :: m(n), rho(n), x(dim, n), f(n_pairs)
    integer, intent(in) :: pair_i(n_pairs), pair_j(n_pairs)
    real(dp), intent(out) :: l_mat(dim, dim, n)
    integer, intent(out) :: status
    l_mat = 0.0_dp
    status = pairs_in(pair_i, pair_j, n)
    if (status /= status_ok) return
    call core_cspm_gradient_matrices(m, rho, x, pair_i, pair_j, f, l_mat, status)
  end subroutine cspm_gradient_matrices

  !> Adds the CSPM-corrected pressure term (sph_forces::pressure_acceleration_cspm).
  subroutine pressure_acceleration_cspm(dim, n, m, rho, p, x, n_pairs, pair_i, pair_j, f, l_mat, &
                                        dvdt, status)
    integer, intent(in) :: dim, n, n_pairs
    real(dp), intent(in) :: m(n), rho(n), p(n), x(dim, n), f(n_pairs), l_mat(dim, dim, n)
    integer, intent(in) :: pair_i(n_pairs), pair_j(n_pairs)
    real(dp), intent(inout) :: dvdt(dim, n)
    integer, intent(out) :: status
    status = pairs_in(pair_i, pair_j, n)
    if (status /= status_ok) return
    call core_pressure_acceleration_cspm(m, rho, p, x, pair_i, pair_j, f, l_mat, dvdt, status)
  end subroutine pressure_acceleration_cspm

  !> Adds the laminar viscous term, Eq. (14) (sph_forces::morris_viscosity).
  subroutine morris_viscosity(dim, n, m, rho, nu, h, x, v, n_pairs, pair_i, pair_j, f, dvdt, &
                              status)
    integer, intent(in) :: dim, n, n_pairs
    real(dp), intent(in) :: m(n), rho(n), nu, h, x(dim, n), v(dim, n), f(n_pairs)
    integer, intent(in) :: pair_i(n_pairs), pair_j(n_pairs)
    real(dp), intent(inout) :: dvdt(dim, n)
    integer, intent(out) :: status
    status = pairs_in(pair_i, pair_j, n)
    if (status /= status_ok) return
    call core_morris_viscosity(m, rho, nu, h, x, v, pair_i, pair_j, f, dvdt)
  end subroutine morris_viscosity

  !> Adds Monaghan's artificial viscosity (sph_forces::artificial_viscosity).
  subroutine artificial_viscosity(dim, n, m, rho, c0, alpha, beta, h, x, v, n_pairs, pair_i, &
                                  pair_j, f, dvdt, status)
    integer, intent(in) :: dim, n, n_pairs
    real(dp), intent(in) :: m(n), rho(n), c0, alpha, beta, h, x(dim, n), v(dim, n), f(n_pairs)
    integer, intent(in) :: pair_i(n_pairs), pair_j(n_pairs)
    real(dp), intent(inout) :: dvdt(dim, n)
    integer, intent(out) :: status
    status = pairs_in(pair_i, pair_j, n)
    if (status /= status_ok) return
    call core_artificial_viscosity(m, rho, c0, alpha, beta, h, x, v, pair_i, pair_j, f, dvdt)
  end subroutine artificial_viscosity

  !> Adds the repulsion of type I virtual particles (sph_external::lennard_jones).
  subroutine lennard_jones(dim, n, d, r0, x, n_pairs, pair_i, pair_j, n_fluid, dvdt, status)
    integer, intent(in) :: dim, n, n_pairs, n_fluid
    real(dp), intent(in) :: d, r0, x(dim, n)
    integer, intent(in) :: pair_i(n_pairs), pair_j(n_pairs)
    real(dp), intent(inout) :: dvdt(dim, n)
    integer, intent(out) :: status
    status = pairs_in(pair_i, pair_j, n)
    if (status == status_ok .and. (n_fluid < 0 .or. n_fluid > n)) status = status_bad_argument
    if (status /= status_ok) return
    call core_lennard_jones(d, r0, x, pair_i, pair_j, n_fluid, dvdt)
  end subroutine lennard_jones

  !> Pressure, density, mass and viscous velocity of type II wall particles
  !> (sph_boundaries::adami_wall_state); no_slip = 1 mirrors the fluid velocity.
  subroutine adami_wall_state(dim, n, n_fluid, rho0, b, gamma, g, no_slip, volume, x, v, rho, p, &
                              m, n_pairs, pair_i, pair_j, w, v_visc, status)
    integer, intent(in) :: dim, n, n_fluid, n_pairs, no_slip
    real(dp), intent(in) :: rho0, b, gamma, g(dim), volume, x(dim, n), v(dim, n), w(n_pairs)
    real(dp), intent(inout) :: rho(n), p(n), m(n), v_visc(dim, n)
    integer, intent(in) :: pair_i(n_pairs), pair_j(n_pairs)
    integer, intent(out) :: status
    status = pairs_in(pair_i, pair_j, n)
    if (status == status_ok .and. (n_fluid < 0 .or. n_fluid > n)) status = status_bad_argument
    if (status /= status_ok) return
    call core_adami_wall_state(n_fluid, rho0, b, gamma, g, no_slip /= 0, volume, x, v, rho, p, m, &
                               pair_i, pair_j, w, v_visc, status)
  end subroutine adami_wall_state

  !> Particle shifting of the fluid particles 1 .. n_fluid (sph_shifting::particle_shifting,
  !> Lind et al. 2012): x, v and rho are moved in place; largest is the largest shift and
  !> n_surface the particles left alone as free-surface ones.
  subroutine particle_shifting(dim, n, n_fluid, kernel_id, h, coefficient, x, v, m, rho, &
                               n_pairs, pair_i, pair_j, largest, n_surface, status, period)
    integer, intent(in) :: dim, n, n_fluid, kernel_id, n_pairs
    real(dp), intent(in) :: h, coefficient, m(n)
    real(dp), intent(inout) :: x(dim, n), v(dim, n), rho(n)
    integer, intent(in) :: pair_i(n_pairs), pair_j(n_pairs)
    real(dp), intent(out) :: largest
    integer, intent(out) :: n_surface, status
    real(dp), intent(in) :: period(dim)  !< L per direction, 0: not periodic (the default)
    !f2py real(dp) optional, intent(in), dimension(dim), depend(dim) :: period = 0
    largest = 0.0_dp
    n_surface = 0
    status = kernel_arguments(kernel_id, dim, h)
    if (status == status_ok) status = periods_in(period)
    if (status == status_ok) status = ordered_pairs_in(pair_i, pair_j, n)
    if (status == status_ok .and. (n_fluid < 0 .or. n_fluid > n .or. &
        .not. (coefficient >= 0.0_dp .and. coefficient <= 1.0_dp))) status = status_bad_argument
    if (status /= status_ok) return
    call core_particle_shifting(kernel_id, n_fluid, h, coefficient, x, v, m, rho, pair_i, &
                                pair_j, period, largest, n_surface, status)
  end subroutine particle_shifting

  !> A gate's lift and its speed at the times t (sph_gate::gate_lift).
  subroutine gate_lift(law, length, time, speed, top, n, t, lift, rate, status)
    integer, intent(in) :: law, n
    real(dp), intent(in) :: length, time, speed, top, t(n)
    real(dp), intent(out) :: lift(n), rate(n)
    integer, intent(out) :: status
    integer :: k
    lift = 0.0_dp
    rate = 0.0_dp
    status = status_ok
    if (law < 0 .or. law > 2 .or. .not. (length > 0.0_dp .and. time > 0.0_dp .and. &
        speed >= 0.0_dp .and. top >= 0.0_dp)) then
      status = status_bad_argument
      return
    end if
    do k = 1, n
      call core_gate_lift(law, length, time, speed, top, t(k), lift(k), rate(k))
    end do
  end subroutine gate_lift

  !> The rates of a fluid at one state on the pairs given (sph_momentum::fluid_rates):
  !> the settings' n_pairs SPH pairs first in pair_i/pair_j, its n_lj fluid-contour pairs
  !> last (the arrays may be longer: a caller's buffers), the SPH pairs in any order (this
  !> routine puts the fluid's own first, as the search does). The tally's ran says which terms
  !> were evaluated, n_pairs how many SPH pairs are within the support, work the power of
  !> each budget entry at this state (W, not J). It evaluates them `repeat` times (at
  !> least once) on the same state, and `seconds` is the shortest of those evaluations,
  !> timed here, without the checks and the call from Python (benchmarks/bench_floor.py).
  subroutine fluid_rates(dim, n, n_fluid, n_set, settings, n_const, constants, x, v, m, rho, p, &
                         max_pairs, pair_i, pair_j, dvdt, drhodt, n_tally, tally, repeat, &
                         seconds, status)
    integer, intent(in) :: dim, n, n_fluid, n_set, n_const, max_pairs, n_tally
    integer, intent(in) :: repeat                   !< evaluations to time (at least 1)
    real(dp), intent(out) :: seconds                !< the shortest of them
    integer, intent(in) :: settings(n_set)
    real(dp), intent(in) :: constants(n_const), x(dim, n), v(dim, n)
    real(dp), intent(inout) :: m(n), rho(n), p(n), dvdt(dim, n), drhodt(n), tally(n_tally)
    integer, intent(in) :: pair_i(max_pairs), pair_j(max_pairs)
    integer, intent(out) :: status
    type(fluid_setup) :: s
    type(loop_tally) :: y
    real(dp), allocatable :: w(:), f(:), v_visc(:, :)
    integer, allocatable :: sph_i(:), sph_j(:)
    real(dp) :: power(n_budget)
    logical :: ran(n_terms)
    integer :: np, nl, k, n_inner
    integer(int64) :: t0, t1, rate
    seconds = 0.0_dp
    status = layout_in(n_set, n_const, n_tally)
    if (status /= status_ok) return
    s = setup_from(n_fluid, settings, constants)
    status = fluid_arguments(s, dim, n)
    np = settings(s_n_pairs)
    nl = settings(s_n_lj)
    if (status == status_ok .and. (np < 0 .or. nl < 0 .or. np + nl > max_pairs)) &
      status = status_bad_argument
    if (status == status_ok) status = ordered_pairs_in(pair_i(:np), pair_j(:np), n)
    if (status == status_ok) status = pairs_in(pair_i(max_pairs - nl + 1:), &
                                               pair_j(max_pairs - nl + 1:), n)
    if (status /= status_ok) return
    allocate (w(np), f(np), v_visc(dim, n), sph_i(np), sph_j(np), stat=status)
    status = allocation_status(status)
    if (status /= status_ok) return
    ! the SPH pairs as the search leaves them: the fluid's own first, then those with walls
    sph_i = pair_i(:np)
    sph_j = pair_j(:np)
    call core_split_pairs(n_fluid, sph_i, sph_j, n_inner, status)
    if (status /= status_ok) return
    y = tally_from(tally)
    seconds = huge(1.0_dp)
    do k = 1, max(repeat, 1)
      call system_clock(t0, rate)
      call core_fluid_rates(s, x, v, m, rho, p, sph_i, sph_j, n_inner, &
                            pair_i(max_pairs - nl + 1:), pair_j(max_pairs - nl + 1:), w, f, &
                            dvdt, drhodt, v_visc, ran, y%n_pairs, status, power)
      call system_clock(t1)
      seconds = min(seconds, real(t1 - t0, dp) / real(rate, dp))
      if (status /= status_ok) return
    end do
    y%ran = ran
    y%work = power
    call tally_into(y, tally)
  end subroutine fluid_rates

end module sph_testing
