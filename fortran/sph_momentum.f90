!> Stage 10 of the flowchart (Fig. 8), "momentum equation solution", for a fluid:
!> the rates of every fluid particle at one state, steps 2 and 4 to 10 in one call.
!>
!> Which terms a run evaluates is sph_terms' table: `fluid_rates` asks it (`terms_on`)
!> once, from the run's switches and facts, and evaluates the rows it switches on. Each
!> term is written once, as a function of one pair in the module of its stage
!> (sph_kernels::kernel_and_factor, sph_density::continuity_pair, ...), and evaluated in
!> one of two loop forms that give the same numbers, bit for bit:
!>
!> * per_equation (fused = .false.): the kernel values of every pair stored,
!>   then one loop over the pairs per term (sph_density::continuity_rate,
!>   sph_forces::pressure_acceleration, ...), as a reader meets the equations;
!> * fused (the default of a case): one pass over the fluid-wall pairs for the
!>   wall state (step 2), then one pass over all pairs that computes the kernel
!>   of the pair once and adds every term the case switches on, and the walls'
!>   power for the energy budget.
!>
!> Both keep one accumulator per term and add them in the order of Eq. (10)
!> (`momentum_balance`), so that the sums are taken in the same order in both.
!> Summation density and the CSPM matrices need the kernel values before the
!> pass; with those switched on, the fused form stores them first too.
module sph_momentum
  !$ use omp_lib, only: omp_get_max_threads, omp_get_thread_num
  use, intrinsic :: iso_fortran_env, only: int64
  use sph_kinds, only: dp
  use sph_status, only: status_ok, allocation_status
  use sph_kernels, only: kernel_and_factor, kernel_alpha, pair_kernels, block_kernels, &
                         support_factor
  use sph_eos, only: tait_pressure, sound_speed_squared
  use sph_density, only: summation_density, shepard_density, continuity_rate, &
                         density_diffusion_rate, continuity_pair, density_diffusion_pair, &
                         hydrostatic_density_difference
  use sph_boundaries, only: adami_wall_state, wall_pressure_pair, wall_state
  use sph_periodic, only: periodic_image, periodic_factors
  use sph_forces, only: pressure_acceleration, cspm_gradient_matrices, &
                        pressure_acceleration_cspm, artificial_viscosity, morris_viscosity, &
                        pressure_pair, cspm_pressure_pair, artificial_viscosity_pair, &
                        morris_pair, apply_cspm
  use sph_external, only: add_gravity, central_force, lennard_jones
  use sph_search, only: pair_store, search_pairs
  use sph_budget, only: dissipation_power, wall_power, wall_power_pair
  use sph_terms, only: terms, terms_on, n_terms, n_switches, n_conditions, n_budget, &
                       sw_summation, sw_mass, sw_no_slip, c_fused, c_continuity, &
                       c_kernels_stored, c_contour, c_central_force, c_budget, sw_cspm, &
                       sw_surface, b_artificial, b_morris, b_diffusion, b_walls, t_kernel, &
                       t_stored_kernels, t_summation, t_shepard, t_pressure, t_wall_state, &
                       t_continuity, t_diffusion, t_hydrostatic, t_pressure_gradient, &
                       t_cspm_matrices, t_cspm_gradient, t_artificial, t_morris, &
                       t_body_force, t_lennard_jones, t_momentum, t_central_force, &
                       t_wall_power
  use sph_setup, only: fluid_setup
  implicit none
  private
  public :: fluid_rates, momentum_balance, fluid_evaluate, rate_conditions

  !> Pairs whose kernels the fused pass computes together, before it adds their terms
  integer, parameter :: block_size = 64

  !> What every block of the fused pass reads besides the particles: its constants and
  !> which terms are on, set once per pass (fused_pass)
  type :: pass_setup
    integer :: kernel_id = 0
    real(dp) :: alpha = 0, inv_h = 0, r2_support = 0  !< the kernel's alpha_d, 1/h, (k h)^2
    real(dp) :: coeff = 0                 !< 2 delta h c0 of the density diffusion
    real(dp) :: c0 = 0, av_alpha = 0, av_beta = 0, h = 0  !< the artificial viscosity's
    real(dp) :: nu = 0, eta2 = 0          !< the Morris term's nu and eta^2 (m^2)
    real(dp) :: g(3) = 0, per(3) = 0, inv(3) = 0  !< gravity; L and 1/L (0: not periodic)
    logical :: periodic = .false.
    logical :: do_c = .false., do_d = .false., hydro = .false., do_p = .false.
    logical :: cspm = .false., do_av = .false., do_mv = .false., do_wp = .false.
  end type pass_setup

contains

  !> The conditions of sph_terms' rows for one evaluation: the run's switches, then the
  !> facts (the loop form, whether rho follows Eq. (9), whether the kernel values are
  !> kept for every pair, whether there are fluid-contour pairs and a central force, and
  !> whether the budget's powers are asked for).
  pure function rate_conditions(s, n_contour, budget) result(condition)
    type(fluid_setup), intent(in) :: s
    integer, intent(in) :: n_contour        !< fluid-contour pairs of this evaluation
    logical, intent(in) :: budget           !< the budget's powers asked for
    logical :: condition(n_conditions)
    condition(1:n_switches) = s%switch
    condition(c_fused) = s%fused
    condition(c_continuity) = s%switch(sw_mass) .and. .not. s%switch(sw_summation)
    condition(c_kernels_stored) = .not. s%fused .or. (s%switch(sw_mass) .and. &
      s%switch(sw_summation)) .or. (s%switch(sw_surface) .and. s%switch(sw_cspm))
    condition(c_contour) = n_contour > 0
    condition(c_central_force) = s%omega2 > 0.0_dp
    condition(c_budget) = budget
  end function rate_conditions

  !> The rates of a fluid, Eqs. (4), (8), (9) and (10), at one state: steps 2 and 4 to 10
  !> of the flowchart (Fig. 8) on the pair list of step 3, in the loop form `s%fused` asks
  !> for (see the module's comment; both give the same numbers).
  !>
  !> Particles 1..n_fluid are fluid, the rest virtual; `pair_i, pair_j` are the pairs of
  !> the SPH sums (fluid with fluid and with type II walls), `lj_i, lj_j` the fluid's pairs
  !> with the type I contour (Lennard-Jones only). In order: summation density (Eq. 4)
  !> into the fluid's rho; Tait pressure (Eq. 8) into its p; the type II walls' P, rho, m
  !> and viscous velocity from the fluid (Adami et al. 2012) into the wall entries and
  !> `v_visc`; d rho/dt of Eq. (9) with its diffusion; dv/dt of Eq. (10).
  !> `w` and `f` are work arrays of the size of the pair list. The SPH pairs come as
  !> sph_search::search_pairs leaves them: those of two fluid particles first (1 .. n_inner),
  !> then those of the fluid with type II walls.
  subroutine fluid_rates(s, x, v, m, rho, p, pair_i, pair_j, n_inner, lj_i, lj_j, w, f, dvdt, &
                         drhodt, v_visc, ran, n_within, status, power)
    type(fluid_setup), intent(in) :: s                !< the run's constants and switches
    real(dp), contiguous, intent(in) :: x(:, :), v(:, :)  !< positions, velocities (dim, n)
    real(dp), contiguous, intent(inout) :: m(:), rho(:), p(:) !< fluid rho, p and wall entries set
    integer, contiguous, intent(in) :: pair_i(:), pair_j(:)   !< the SPH pairs
    integer, intent(in) :: n_inner                            !< of them, fluid with fluid
    integer, contiguous, intent(in) :: lj_i(:), lj_j(:)       !< the fluid-contour pairs
    real(dp), contiguous, intent(inout) :: w(:), f(:)         !< work: W_ab, F_ab per SPH pair
    real(dp), contiguous, intent(out) :: dvdt(:, :)           !< dv/dt (dim, n), fluid columns
    real(dp), contiguous, intent(out) :: drhodt(:)            !< d rho/dt, fluid entries
    real(dp), contiguous, intent(out) :: v_visc(:, :)         !< velocity the Morris term sees
    logical, intent(out) :: ran(n_terms)                      !< the terms evaluated
    integer, intent(out) :: n_within                          !< SPH pairs within the support
    integer, intent(out) :: status                            !< status_no_memory, or ok
    !> the power of the terms that are not conservative at this state, in the order of
    !> sph_terms' budget (the shifting's entry, not a rate, is 0 here)
    real(dp), intent(out), optional :: power(n_budget)
    real(dp), allocatable :: acc_c(:), acc_d(:), acc_p(:, :), acc_av(:, :), acc_mv(:, :)
    real(dp), allocatable :: fresh(:), l_mat(:, :, :), c2(:)
    logical :: on(n_terms)
    real(dp) :: lj_power, walls_power
    integer :: n, dim, a, nf

    n = size(x, 2)
    dim = size(x, 1)
    nf = s%n_fluid
    on = terms_on(rate_conditions(s, size(lj_i), present(power)))
    ran = on .and. .not. terms(:)%loop
    n_within = 0
    dvdt = 0.0_dp
    drhodt = 0.0_dp
    ! an accumulator for each term (those of the terms off are not read, nor set to 0)
    allocate (acc_c(n), acc_d(n), acc_p(dim, n), acc_av(dim, n), acc_mv(dim, n), &
              fresh(merge(n, 0, on(t_summation) .or. on(t_shepard))), &
              l_mat(dim, dim, merge(n, 0, on(t_cspm_matrices))), c2(n), stat=status)
    status = allocation_status(status)
    if (status /= status_ok) return
    if (on(t_continuity)) acc_c = 0.0_dp
    if (on(t_diffusion)) acc_d = 0.0_dp
    if (on(t_pressure_gradient) .or. on(t_cspm_gradient)) acc_p = 0.0_dp
    if (on(t_artificial)) acc_av = 0.0_dp
    if (on(t_morris)) acc_mv = 0.0_dp
    ! 5 kernel definition, stored: for every loop of the per-equation form, and before
    !   the fused pass where summation density or CSPM needs the values first
    if (on(t_stored_kernels)) call pair_kernels(s%kernel_id, x, s%h, pair_i, pair_j, w, f, s%period)
    ! 6 mass conservation by summation (Eq. 4): the density step 4 reads
    if (on(t_shepard)) then
      call shepard_density(m, rho, s%w_self, pair_i, pair_j, w, fresh, status)
      if (status /= status_ok) return
    else if (on(t_summation)) then
      call summation_density(m, s%w_self, pair_i, pair_j, w, fresh)
    end if
    if (on(t_summation) .or. on(t_shepard)) rho(1:nf) = fresh(1:nf)
    ! 4 pressure, Eq. (8)
    if (on(t_pressure)) then
      !$omp parallel do schedule(static) if (nf > 1000)
      do a = 1, nf
        p(a) = tait_pressure(rho(a), s%rho0, s%b, s%gamma)
      end do
      !$omp end parallel do
    end if
    ! 2 boundary conditions: the type II walls' state from the fluid (after 4)
    if (on(t_wall_state)) then
      if (s%fused) then
        call fused_wall_state(s, x, v, rho, p, m, pair_i(n_inner + 1:), pair_j(n_inner + 1:), &
                              v_visc, status)
      else
        call adami_wall_state(nf, s%rho0, s%b, s%gamma, s%g(:dim), s%switch(sw_no_slip), &
                              s%volume, x, v, rho, p, m, pair_i, pair_j, w, v_visc, status, &
                              s%period)
      end if
      if (status /= status_ok) return
    else
      v_visc = v
    end if
    ! c^2 of Eq. (8) of the fluid (the density diffusion's), once for both loop forms
    c2 = 0.0_dp
    if (on(t_diffusion)) then
      !$omp parallel do schedule(static) if (nf > 1000)
      do a = 1, nf
        c2(a) = sound_speed_squared(rho(a), s%rho0, s%b, s%gamma)
      end do
      !$omp end parallel do
    end if
    ! 7 the CSPM matrices, before the pressure term that they correct
    if (on(t_cspm_matrices)) then
      call cspm_gradient_matrices(m, rho, x, pair_i, pair_j, f, l_mat, status, s%period)
      if (status /= status_ok) return
    end if
    ! 6 and 7: the pair sums, each term into its own accumulator
    walls_power = 0.0_dp
    if (s%fused) then
      call fused_pass(s, on, x, v, v_visc, m, rho, p, c2, pair_i, pair_j, n_inner, l_mat, acc_c, &
                      acc_d, acc_p, acc_av, acc_mv, n_within, walls_power, status)
      if (status /= status_ok) return
    else
      ! a pair of a list kept with a skin beyond the support has W = F = 0 and adds zeros
      n_within = count(w /= 0.0_dp .or. f /= 0.0_dp)
      if (on(t_continuity)) call continuity_rate(m, x, v, pair_i, pair_j, f, acc_c, s%period)
      if (on(t_diffusion)) then
        call density_diffusion_rate(nf, s%delta, s%h, s%c0, s%rho0, s%b, s%gamma, s%g(:dim), &
                                    on(t_hydrostatic), m, rho, x, pair_i, pair_j, f, acc_d, &
                                    status, c2, s%period)
        if (status /= status_ok) return
      end if
      if (on(t_cspm_gradient)) then
        call pressure_acceleration_cspm(m, rho, p, x, pair_i, pair_j, f, l_mat, acc_p, status, &
                                        s%period)
      else if (on(t_pressure_gradient)) then
        call pressure_acceleration(m, rho, p, x, pair_i, pair_j, f, acc_p, status, s%period)
      end if
      if (status /= status_ok) return
      if (on(t_artificial)) &
        call artificial_viscosity(m, rho, s%c0, s%av_alpha, s%av_beta, s%h, x, v, pair_i, &
                                  pair_j, f, acc_av, s%period, nf)
      if (on(t_morris)) &
        call morris_viscosity(m, rho, s%nu, s%h, x, v_visc, pair_i, pair_j, f, acc_mv, &
                              s%period, s%eta2_in_h2)
      if (on(t_wall_power)) walls_power = wall_power(s%kernel_id, nf, s%h, x, v, m, rho, p, &
                                                     pair_i, pair_j, s%period)
    end if
    if (on(t_continuity)) drhodt = acc_c
    if (on(t_diffusion)) drhodt = drhodt + acc_d
    ! 8 external forces and 10 the momentum balance
    call momentum_balance(on, nf, acc_p, acc_av, acc_mv, s%g_body(:dim), s%lj_d, s%lj_r0, x, &
                          lj_i, lj_j, dvdt, s%period, m, v, lj_power, s%omega2)
    ! 9 the energy budget: what the dissipative terms and the walls do to the fluid's energy
    if (present(power)) then
      power = 0.0_dp
      ! an empty accumulator says that its term is off
      call dissipation_power(nf, m, v, rho, p, acc_av(:, :merge(n, 0, on(t_artificial))), &
                             acc_mv(:, :merge(n, 0, on(t_morris))), &
                             acc_d(:merge(n, 0, on(t_diffusion))), power(b_artificial), &
                             power(b_morris), power(b_diffusion))
      if (.not. on(t_momentum)) then  ! the accelerations are not applied
        power(b_artificial) = 0.0_dp
        power(b_morris) = 0.0_dp
      end if
      power(b_walls) = walls_power + lj_power  ! the type II walls', the contour's force
    end if
    status = status_ok
  end subroutine fluid_rates

  !> Steps 3 and 2, 4 to 10 of the flowchart (Fig. 8) at one state: the pair search
  !> (sph_search: particles 1 .. n_searched, pairs of two walls left out, those with the
  !> type I contour, beyond particle n_sph, written apart), then `fluid_rates` on the two
  !> lists. n_pairs and n_lj are how many SPH and contour pairs were found.
  subroutine fluid_evaluate(s, x, v, m, rho, p, dvdt, drhodt, ran, n_pairs, n_lj, status)
    type(fluid_setup), intent(in) :: s
    real(dp), contiguous, intent(in) :: x(:, :), v(:, :)
    real(dp), contiguous, intent(inout) :: m(:), rho(:), p(:)
    real(dp), contiguous, intent(out) :: dvdt(:, :), drhodt(:)
    logical, intent(out) :: ran(n_terms)
    integer, intent(out) :: n_pairs, n_lj, status
    type(pair_store) :: store
    real(dp), allocatable :: v_visc(:, :)
    integer :: top
    ran = .false.
    n_pairs = 0
    n_lj = 0
    call search_pairs(store, s%grid, x(:, :s%n_searched), s%r_cut, s%n_fluid, s%n_sph, status, &
                      s%period)
    if (status /= status_ok) return
    allocate (v_visc(size(v, 1), size(v, 2)), stat=status)
    status = allocation_status(status)
    if (status /= status_ok) return
    top = size(store%pair_i)
    call fluid_rates(s, x, v, m, rho, p, store%pair_i(:store%n_near), &
                     store%pair_j(:store%n_near), store%n_inner, &
                     store%pair_i(top - store%n_far + 1:), &
                     store%pair_j(top - store%n_far + 1:), store%w(:store%n_near), &
                     store%f(:store%n_near), dvdt, drhodt, v_visc, ran, n_pairs, status)
    n_lj = store%n_far
  end subroutine fluid_evaluate

  !> The momentum balance, Eq. (10), as the sum it is:
  !> $$\frac{d\mathbf{v}_a}{dt} = \underbrace{-\sum_b m_b \left(\frac{P_a}{\rho_a^2} +
  !>   \frac{P_b}{\rho_b^2}\right)\nabla_a W_{ab}}_{\text{7: Eq. (6)}}
  !>   \underbrace{-\sum_b m_b \Pi_{ab} \nabla_a W_{ab}}_{\text{7: artificial viscosity}}
  !>   + \underbrace{\sum_b m_b c_{ab} \mathbf{v}_{ab}}_{\text{7: Eq. (14)}}
  !>   + \underbrace{\mathbf{g} - \Omega^2 X_a}_{8} + \underbrace{\sum_b \mathbf{f}_{ab}}_{\text{8: type I walls}},$$
  !> the three sums of step 7 as their loops left them, added in this order, then gravity
  !> (sph_external::add_gravity), a central force (sph_external::central_force, with
  !> omega2 > 0) and the Lennard-Jones repulsion (sph_external::lennard_jones).
  !> A term that is not on (sph_terms) adds nothing; with routines.momentum_equation off
  !> dv/dt = 0.
  pure subroutine momentum_balance(on, n_fluid, acc_p, acc_av, acc_mv, g_body, lj_d, lj_r0, &
                                   x, lj_i, lj_j, dvdt, period, m, v, lj_power, omega2)
    logical, intent(in) :: on(n_terms)                 !< the terms on (sph_terms::terms_on)
    integer, intent(in) :: n_fluid                     !< particles 1..n_fluid are fluid
    real(dp), contiguous, intent(in) :: acc_p(:, :)    !< pressure term (Eq. 6 or CSPM)
    real(dp), contiguous, intent(in) :: acc_av(:, :)   !< artificial viscosity
    real(dp), contiguous, intent(in) :: acc_mv(:, :)   !< laminar viscosity (Eq. 14)
    real(dp), contiguous, intent(in) :: g_body(:)      !< body force
    real(dp), intent(in) :: lj_d, lj_r0                !< Lennard-Jones strength and cut-off
    real(dp), contiguous, intent(in) :: x(:, :)        !< positions
    integer, contiguous, intent(in) :: lj_i(:), lj_j(:) !< fluid-contour pairs
    real(dp), contiguous, intent(out) :: dvdt(:, :)    !< dv/dt
    real(dp), contiguous, intent(in) :: period(:)      !< L per direction (0: not periodic)
    !> the power of the Lennard-Jones force on the fluid, sum m_a v_a . f_a (the change it
    !> makes to sum m_a v_a . dv_a/dt; the energy budget's, sph_budget)
    real(dp), contiguous, intent(in) :: m(:), v(:, :)
    real(dp), intent(out) :: lj_power
    real(dp), intent(in) :: omega2                     !< Omega^2 of a central force (0: none)
    integer :: a
    lj_power = 0.0_dp
    dvdt = 0.0_dp
    if (.not. on(t_momentum)) return
    if (on(t_pressure_gradient) .or. on(t_cspm_gradient)) then  ! the fluid's columns only
      do a = 1, n_fluid
        dvdt(:, a) = acc_p(:, a)
        if (on(t_artificial)) dvdt(:, a) = dvdt(:, a) + acc_av(:, a)
        if (on(t_morris)) dvdt(:, a) = dvdt(:, a) + acc_mv(:, a)
      end do
    end if
    if (on(t_body_force)) call add_gravity(g_body, dvdt(:, 1:n_fluid))
    if (on(t_central_force)) call central_force(omega2, x(:, 1:n_fluid), dvdt(:, 1:n_fluid))
    if (on(t_lennard_jones)) then
      lj_power = -fluid_power(n_fluid, m, v, dvdt)
      call lennard_jones(lj_d, lj_r0, x, lj_i, lj_j, n_fluid, dvdt, period)
      lj_power = lj_power + fluid_power(n_fluid, m, v, dvdt)
    end if
  end subroutine momentum_balance

  !> sum over the fluid of m_a v_a . a_a
  pure real(dp) function fluid_power(n_fluid, m, v, a) result(power)
    integer, intent(in) :: n_fluid
    real(dp), contiguous, intent(in) :: m(:), v(:, :), a(:, :)
    integer :: k
    power = 0.0_dp
    do k = 1, n_fluid
      power = power + m(k) * sum(v(:, k) * a(:, k))
    end do
  end function fluid_power

  !> Step 2 in the fused form: the same sums as sph_boundaries::adami_wall_state, over
  !> the fluid-wall pairs only (the list's second segment, sph_search::search_pairs),
  !> block by block: each block's distances, then its kernels at once
  !> (sph_kernels::block_kernels), then each pair within the support added to its wall
  !> particle. On several threads each takes a contiguous run of the pairs into its own
  !> sums, added in the order of the threads (as in fused_pass).
  subroutine fused_wall_state(s, x, v, rho, p, m, pair_i, pair_j, v_visc, status)
    type(fluid_setup), intent(in) :: s
    real(dp), contiguous, intent(in) :: x(:, :), v(:, :)
    real(dp), contiguous, intent(inout) :: rho(:), p(:), m(:)
    integer, contiguous, intent(in) :: pair_i(:), pair_j(:)   !< fluid-wall pairs only
    real(dp), contiguous, intent(out) :: v_visc(:, :)
    integer, intent(out) :: status
    real(dp), allocatable :: sum_w(:), sum_p(:), w_t(:, :), p_t(:, :), v_t(:, :, :)
    real(dp) :: alpha, inv_h, r2_support, per(size(x, 1)), inv(size(x, 1))
    integer :: n, dim, nt, t, k, wl, first, last, n_fluid
    n = size(x, 2)
    dim = size(x, 1)
    n_fluid = s%n_fluid
    call periodic_factors(dim, per, inv, s%period)
    nt = 1
    !$ nt = omp_get_max_threads()
    if (size(pair_i) < 4 * block_size) nt = 1
    allocate (sum_w(n), sum_p(n), w_t(n_fluid + 1:n, nt - 1), p_t(n_fluid + 1:n, nt - 1), &
              v_t(dim, n_fluid + 1:n, nt - 1), stat=status)
    status = allocation_status(status)
    if (status /= status_ok) return
    alpha = kernel_alpha(s%kernel_id, dim, s%h)
    inv_h = 1.0_dp / s%h
    r2_support = (support_factor(s%kernel_id) * s%h)**2
    sum_w(n_fluid + 1:n) = 0.0_dp
    sum_p(n_fluid + 1:n) = 0.0_dp
    v_visc(:, 1:n_fluid) = v(:, 1:n_fluid)
    v_visc(:, n_fluid + 1:n) = 0.0_dp
    if (nt == 1) then
      call add_pairs(1, size(pair_i), sum_w(n_fluid + 1:), sum_p(n_fluid + 1:), &
                     v_visc(:, n_fluid + 1:))
    else
      !$omp parallel default(shared) private(t, first, last, wl) num_threads(nt)
      t = 0
      !$ t = omp_get_thread_num()
      first = 1 + int(int(size(pair_i), int64) * t / nt)
      last = int(int(size(pair_i), int64) * (t + 1) / nt)
      if (t == 0) then
        call add_pairs(first, last, sum_w(n_fluid + 1:), sum_p(n_fluid + 1:), &
                       v_visc(:, n_fluid + 1:))
      else
        w_t(:, t) = 0.0_dp
        p_t(:, t) = 0.0_dp
        v_t(:, :, t) = 0.0_dp
        call add_pairs(first, last, w_t(:, t), p_t(:, t), v_t(:, :, t))
      end if
      !$omp barrier
      !$omp do schedule(static)
      do wl = n_fluid + 1, n
        do k = 1, nt - 1
          sum_w(wl) = sum_w(wl) + w_t(wl, k)
          sum_p(wl) = sum_p(wl) + p_t(wl, k)
          v_visc(:, wl) = v_visc(:, wl) + v_t(:, wl, k)
        end do
      end do
      !$omp end do
      !$omp end parallel
    end if
    call wall_state(n_fluid, s%rho0, s%b, s%gamma, s%switch(sw_no_slip), s%volume, sum_w, sum_p, &
                    v, rho, p, m, v_visc)

  contains

    !> The pairs first .. last into the walls' sums given (column 1 is particle n_fluid + 1).
    subroutine add_pairs(first, last, s_w, s_p, s_v)
      integer, intent(in) :: first, last
      real(dp), contiguous, intent(inout) :: s_w(:), s_p(:), s_v(:, :)
      real(dp), dimension(block_size) :: r2b, wb, fb, gxb
      real(dp) :: xwf(size(x, 1)), r2, g_dot_x
      integer :: k0, k, kb, nb, d, fl, wl
      do k0 = first, last, block_size
        nb = min(block_size, last - k0 + 1)
        do kb = 1, nb                  ! the distances, and g . X_wf
          k = k0 + kb - 1
          fl = pair_i(k)               ! pair_i < pair_j: the fluid particle of the pair
          wl = pair_j(k)
          xwf = periodic_image(x(:, wl) - x(:, fl), per, inv)
          r2 = 0.0_dp
          g_dot_x = 0.0_dp
          do d = 1, dim
            r2 = r2 + xwf(d)**2
            g_dot_x = g_dot_x + s%g(d) * xwf(d)
          end do
          r2b(kb) = r2
          gxb(kb) = g_dot_x
        end do
        call block_kernels(s%kernel_id, alpha, inv_h, r2b(:nb), wb(:nb), fb(:nb))
        do kb = 1, nb                  ! each pair within the support into its wall's sums
          if (.not. r2b(kb) < r2_support) cycle  ! beyond it (a list kept with a skin): W = 0
          k = k0 + kb - 1
          fl = pair_i(k)
          wl = pair_j(k) - n_fluid
          do d = 1, dim
            s_v(d, wl) = s_v(d, wl) - v(d, fl) * wb(kb)
          end do
          s_w(wl) = s_w(wl) + wb(kb)
          s_p(wl) = s_p(wl) + wall_pressure_pair(p(fl), rho(fl), gxb(kb)) * wb(kb)
        end do
      end do
    end subroutine add_pairs
  end subroutine fused_wall_state

  !> Steps 6 and 7 in the fused form: one pass over the pairs, block by block, first the
  !> fluid's pairs (pairs 1 .. n_inner), then its pairs with type II walls (the rest;
  !> sph_search::search_pairs keeps the list so), each kind in a loop that holds only
  !> its own terms: the density diffusion and the artificial viscosity act between fluid
  !> particles only, the walls' power of the energy budget only between the fluid and a
  !> wall. Per-particle factors (P/rho^2, volumes m/rho, c^2) are computed once, before
  !> the pass, into one table with a column per particle (`q`, see pass_block); the
  !> constants once into a `pass_setup`.
  subroutine fused_pass(s, on, x, v, v_visc, m, rho, p, c2, pair_i, pair_j, n_inner, l_mat, &
                        acc_c, acc_d, acc_p, acc_av, acc_mv, n_within, walls_power, status)
    type(fluid_setup), intent(in) :: s
    logical, intent(in) :: on(n_terms)                !< the terms on (sph_terms::terms_on)
    real(dp), contiguous, intent(in) :: x(:, :), v(:, :), v_visc(:, :)
    real(dp), contiguous, intent(in) :: m(:), rho(:), p(:), l_mat(:, :, :)
    real(dp), contiguous, intent(in) :: c2(:)         !< c^2 of the fluid (0 for walls)
    integer, contiguous, intent(in) :: pair_i(:), pair_j(:)
    integer, intent(in) :: n_inner                    !< pairs 1 .. n_inner: fluid with fluid
    real(dp), contiguous, intent(inout) :: acc_c(:), acc_d(:)     !< (n each)
    real(dp), contiguous, intent(inout) :: acc_p(:, :), acc_av(:, :), acc_mv(:, :)  !< (dim, n)
    integer, intent(out) :: n_within                  !< pairs within the kernel's support
    !> with the wall power on (sph_terms' wall_power row): the walls' power of
    !> sph_budget::wall_power, summed pair by pair in the list's order
    real(dp), intent(out) :: walls_power
    integer, intent(out) :: status
    real(dp), allocatable :: grad_p(:, :)
    real(dp), allocatable :: c_t(:, :), d_t(:, :)                  ! per thread (last index)
    real(dp), allocatable :: p_t(:, :, :), av_t(:, :, :), mv_t(:, :, :), g_t(:, :, :)
    real(dp), allocatable :: q(:, :)                   ! the particles' values a pair reads
    real(dp), allocatable :: wp(:)                     ! the walls' power of each pair
    type(pass_setup) :: c
    integer :: dim, n, np, nt, t, k, a, n_blocks(2), lo, hi
    dim = size(x, 1)
    n = size(x, 2)
    np = size(pair_i)
    c%kernel_id = s%kernel_id
    c%do_c = on(t_continuity)
    c%do_d = on(t_diffusion)
    c%hydro = on(t_hydrostatic)
    c%do_p = on(t_pressure_gradient) .or. on(t_cspm_gradient)
    c%cspm = on(t_cspm_gradient)
    c%do_av = on(t_artificial)
    c%do_mv = on(t_morris)
    c%do_wp = on(t_wall_power)
    c%alpha = kernel_alpha(s%kernel_id, dim, s%h)
    c%inv_h = 1.0_dp / s%h
    c%r2_support = (support_factor(s%kernel_id) * s%h)**2
    c%eta2 = s%eta2_in_h2 * s%h**2                     ! eta^2 of the Morris term, m^2
    c%coeff = 2.0_dp * s%delta * s%h * s%c0
    c%c0 = s%c0
    c%av_alpha = s%av_alpha
    c%av_beta = s%av_beta
    c%h = s%h
    c%nu = s%nu
    c%g = s%g
    call periodic_factors(3, c%per, c%inv, s%period(1:dim))  ! 0 beyond dim
    c%periodic = any(c%per > 0.0_dp)
    walls_power = 0.0_dp
    n_within = 0
    ! the accumulators of the terms that are off are not read: full size all the same, so
    ! that every array of pass_block has its explicit shape
    allocate (grad_p(dim, n), wp(np), q(2 * dim + 5, n), stat=status)
    status = allocation_status(status)
    if (status /= status_ok) return
    if (c%cspm) grad_p = 0.0_dp
    if (c%do_wp) wp(n_inner + 1:) = 0.0_dp
    !$omp parallel do schedule(static) if (n > 1000)
    do a = 1, n  ! one particle's column after another: X, v, m, rho, P/rho^2, m/rho, c^2
      q(1:dim, a) = x(:, a)
      q(dim + 1:2 * dim, a) = v(:, a)
      q(2 * dim + 1, a) = m(a)
      q(2 * dim + 2, a) = rho(a)
      q(2 * dim + 3, a) = p(a) / rho(a)**2
      q(2 * dim + 4, a) = m(a) / rho(a)
      q(2 * dim + 5, a) = c2(a)
    end do
    !$omp end parallel do
    n_blocks(1) = (n_inner + block_size - 1) / block_size          ! of the fluid's pairs
    n_blocks(2) = (np - n_inner + block_size - 1) / block_size     ! of its pairs with walls
    nt = 1
    !$ nt = omp_get_max_threads()
    if (nt == 1 .or. np <= block_size) then
      call both_kinds(acc_c, acc_d, acc_p, acc_av, acc_mv, grad_p, n_within)
    else
      ! Threads take contiguous runs of blocks of each kind, the first adding into the
      ! accumulators themselves (0 where they begin) and each other into its own, which
      ! are then added in the order of the threads, a run of particles per thread: the
      ! same numbers for the same number of threads, and within round-off of one thread's
      ! (no atomics, no race).
      allocate (c_t(n, nt - 1), d_t(n, nt - 1), p_t(dim, n, nt - 1), av_t(dim, n, nt - 1), &
                mv_t(dim, n, nt - 1), g_t(dim, n, nt - 1), stat=status)
      status = allocation_status(status)
      if (status /= status_ok) return
      !$omp parallel default(shared) private(t, k, lo, hi) reduction(+:n_within)
      t = 0
      !$ t = omp_get_thread_num()
      if (t == 0) then
        call both_kinds(acc_c, acc_d, acc_p, acc_av, acc_mv, grad_p, n_within)
      else
        if (c%do_c) c_t(:, t) = 0.0_dp
        if (c%do_d) d_t(:, t) = 0.0_dp
        if (c%do_p .and. .not. c%cspm) p_t(:, :, t) = 0.0_dp
        if (c%do_av) av_t(:, :, t) = 0.0_dp
        if (c%do_mv) mv_t(:, :, t) = 0.0_dp
        if (c%cspm) g_t(:, :, t) = 0.0_dp
        call both_kinds(c_t(:, t), d_t(:, t), p_t(:, :, t), av_t(:, :, t), mv_t(:, :, t), &
                        g_t(:, :, t), n_within)
      end if
      !$omp barrier
      lo = 1 + int(int(n, int64) * t / nt)        ! this thread's particles
      hi = int(int(n, int64) * (t + 1) / nt)
      do k = 1, nt - 1
        if (c%do_c) acc_c(lo:hi) = acc_c(lo:hi) + c_t(lo:hi, k)
        if (c%do_d) acc_d(lo:hi) = acc_d(lo:hi) + d_t(lo:hi, k)
        if (c%do_p .and. .not. c%cspm) acc_p(:, lo:hi) = acc_p(:, lo:hi) + p_t(:, lo:hi, k)
        if (c%do_av) acc_av(:, lo:hi) = acc_av(:, lo:hi) + av_t(:, lo:hi, k)
        if (c%do_mv) acc_mv(:, lo:hi) = acc_mv(:, lo:hi) + mv_t(:, lo:hi, k)
        if (c%cspm) grad_p(:, lo:hi) = grad_p(:, lo:hi) + g_t(:, lo:hi, k)
      end do
      !$omp end parallel
    end if
    if (c%cspm) call apply_cspm(rho, l_mat, grad_p, acc_p)
    if (c%do_wp) then
      do k = n_inner + 1, np  ! in the list's order: the sum of sph_budget::wall_power
        walls_power = walls_power + wp(k)
      end do
    end if

  contains

    !> The blocks of both kinds of pair, into the accumulators given (on several threads,
    !> a contiguous run of each kind's blocks per thread, within a parallel region), each
    !> block by the pass_block routine of the number of components.
    subroutine both_kinds(s_c, s_d, s_p, s_av, s_mv, s_g, within)
      real(dp), contiguous, intent(inout) :: s_c(:), s_d(:), s_p(:, :), s_av(:, :)
      real(dp), contiguous, intent(inout) :: s_mv(:, :), s_g(:, :)
      integer, intent(inout) :: within
      integer :: kind, block, first, last, lo, hi
      do kind = 1, 2
        lo = merge(1, n_inner + 1, kind == 1)
        hi = merge(n_inner, np, kind == 1)
        !$omp do schedule(static)
        do block = 1, n_blocks(kind)
          first = lo + (block - 1) * block_size
          last = min(first + block_size - 1, hi)
          select case (dim)
          case (2)
            call pass_block_2d(n, np, q, p, v_visc, pair_i, pair_j, first, last, kind == 1, c, &
                               s_c, s_d, s_p, s_av, s_mv, s_g, wp, within)
          case (1)
            call pass_block_1d(n, np, q, p, v_visc, pair_i, pair_j, first, last, kind == 1, c, &
                               s_c, s_d, s_p, s_av, s_mv, s_g, wp, within)
          case default
            call pass_block_3d(n, np, q, p, v_visc, pair_i, pair_j, first, last, kind == 1, c, &
                               s_c, s_d, s_p, s_av, s_mv, s_g, wp, within)
          end select
        end do
        !$omp end do nowait
      end do
    end subroutine both_kinds
  end subroutine fused_pass

  !> The pairs first .. last of the fused pass (fused_pass), at most block_size of them and
  !> all of one kind: two fluid particles (`fluid_pairs`) or a fluid particle and a type
  !> II wall particle. (1) what each pair's factors read: X_ab, |X_ab|^2, v_ab . X_ab,
  !> g . X_ab, the densities and c^2 of both particles; (2) the kernels
  !> (sph_kernels::block_kernels) and the factors with a division (density_diffusion_pair,
  !> artificial_viscosity_pair, between fluid particles), pair after pair with no pair
  !> waiting on another, so that the square roots and divisions of many pairs are under
  !> way at once; (3) pair by pair, the other factors (continuity_pair, pressure_pair,
  !> morris_pair, wall_power_pair) and each term switched on added to both particles, in
  !> the same operations as the term's own loop (sph_density, sph_forces, sph_budget). A
  !> pair of a list kept with a skin that is beyond the support would add zeros and is
  !> left out of (3).
  !>
  !> Every array has its explicit shape, and the number of components `nd` is a constant:
  !> the body is the file sph_pass_block.inc, included in one routine for each number of
  !> components (pass_block_2d, the tanks'; _1d and _3d), so that the compiler unrolls
  !> every loop over the components. The table `q` holds, per particle, X (1 : nd),
  !> v (nd + 1 : 2 nd), then m, rho, P/rho^2, m/rho and c^2.
  subroutine pass_block_2d(n, np, q, p, v_visc, pair_i, pair_j, first, last, fluid_pairs, &
                           c, acc_c, acc_d, acc_p, acc_av, acc_mv, grad_p, wp, n_within)
    integer, parameter :: nd = 2
    include 'sph_pass_block.inc'
  end subroutine pass_block_2d

  !> pass_block_2d for 1 component (the same body)
  subroutine pass_block_1d(n, np, q, p, v_visc, pair_i, pair_j, first, last, fluid_pairs, &
                           c, acc_c, acc_d, acc_p, acc_av, acc_mv, grad_p, wp, n_within)
    integer, parameter :: nd = 1
    include 'sph_pass_block.inc'
  end subroutine pass_block_1d

  !> pass_block_2d for 3 components (the same body)
  subroutine pass_block_3d(n, np, q, p, v_visc, pair_i, pair_j, first, last, fluid_pairs, &
                           c, acc_c, acc_d, acc_p, acc_av, acc_mv, grad_p, wp, n_within)
    integer, parameter :: nd = 3
    include 'sph_pass_block.inc'
  end subroutine pass_block_3d

end module sph_momentum
