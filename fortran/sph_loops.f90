!> The loops of the flowchart: the heat plate's (Fig. 10) and a fluid's (Fig. 8), each up
!> to a number of steps in one call, calling the stages in the order the flowchart takes
!> them. The schemes they step with are sph_integration's; the stages are the modules of
!> their names (sph_search, sph_momentum, sph_heat, ...).
module sph_loops
  use, intrinsic :: iso_fortran_env, only: int64
  use, intrinsic :: ieee_arithmetic, only: ieee_is_finite
  use sph_kinds, only: dp
  use sph_status, only: status_ok
  use sph_mirror, only: mirror_temperature
  use sph_heat, only: laplacian, temperature_rate
  use sph_accuracy, only: largest_change
  use sph_search, only: pair_store, search_pairs
  use sph_external, only: lennard_jones_candidates
  use sph_boundaries, only: plane_depth
  use sph_periodic, only: periodic_image, periodic_factors, wrap_periodic
  use sph_gate, only: gate_lift
  use sph_integration, only: explicit_euler, cfl_time_step, leapfrog, predictor, &
                             predictor_corrector, planes_t
  use sph_momentum, only: fluid_rates
  use sph_budget, only: fluid_energy
  use sph_shifting, only: particle_shifting
  use sph_terms, only: n_terms, n_budget, b_shifting, sw_shifting, t_shifting
  use sph_setup, only: fluid_setup, loop_tally, stop_steps, stop_end, stop_output, stop_bad_dt
  implicit none
  private
  public :: plate_time_steps, fluid_time_steps

  !> The pair list a fluid's loop keeps from one call to the next (a Verlet list): the
  !> list, the fluid's positions and the gate's lift when it was searched, how many of its
  !> contour pairs are within the Lennard-Jones force's reach, and whether it is valid at
  !> all (not before the first search; the facade's caller says when the state changed).
  type, public :: kept_list
    type(pair_store) :: store
    real(dp), allocatable :: x_listed(:, :)   !< the fluid's positions at the search (dim, nf)
    real(dp) :: lift_listed = 0               !< the gate's lift at the search, m
    integer :: n_lj = 0                       !< contour pairs within r0 + skin
    logical :: listed = .false.               !< the list is valid for this state
  end type kept_list

contains

  !> The heat plate's loop of Fig. 10 for up to n_steps steps in one call, each step as
  !> the loop takes it one at a time: 2 the mirrored type II particles
  !> (sph_mirror::mirror_temperature), 9 the Laplacian of Eq. (13) and
  !> dT/dt = alpha lap T (sph_heat), 11 the explicit Euler step
  !> $T_a^{m+1} = T_a^m + \Delta t \, (dT_a/dt)^m$ and 13 the largest change
  !> $\Delta t \max_a |dT_a/dt|$ (sph_accuracy). The same routines in the same order:
  !> the temperatures after every step are those of one step per call, to the last bit.
  !> It stops after a step whose change is at most eps (with `steady`) or is not finite.
  pure subroutine plate_time_steps(t, n_real, mirror, t_wall, corner, start, neighbour, c, &
                                   alpha, dt, energy, steady, eps, n_steps, steps, change)
    real(dp), contiguous, intent(inout) :: t(:)      !< temperature: real, then virtual
    integer, intent(in) :: n_real                    !< real particles (advanced in time)
    integer, contiguous, intent(in) :: mirror(:)     !< real particle each ghost mirrors
    real(dp), contiguous, intent(in) :: t_wall(:)    !< wall temperature behind each ghost
    logical, contiguous, intent(in) :: corner(:)     !< ghost reflected through a corner
    integer, contiguous, intent(in) :: start(:)      !< row offsets of the real particles
    integer, contiguous, intent(in) :: neighbour(:)  !< neighbours, row after row
    real(dp), contiguous, intent(in) :: c(:)         !< Laplacian weights c_ab (Eq. 13)
    real(dp), intent(in) :: alpha, dt, eps           !< diffusivity, time step, steady test
    logical, intent(in) :: energy, steady            !< routines.energy_equation, .accuracy
    integer, intent(in) :: n_steps                   !< the most steps to take
    integer, intent(out) :: steps                    !< the steps taken
    real(dp), intent(out) :: change                  !< the last step's largest change
    real(dp) :: lap(n_real), rate(n_real), ghosts(size(mirror))
    integer :: k
    steps = 0
    change = 0.0_dp
    do k = 1, n_steps
      if (size(mirror) > 0) then                     ! 2 boundary conditions
        call mirror_temperature(t(:n_real), mirror, t_wall, corner, ghosts)
        t(n_real + 1:n_real + size(mirror)) = ghosts
      end if
      call laplacian(t, start, neighbour, c, lap)    ! 9 energy equation
      if (energy) then
        call temperature_rate(alpha, lap, rate)
      else
        rate = 0.0_dp
      end if
      call explicit_euler(dt, rate, t(:n_real))      ! 11 time integration
      change = largest_change(dt, rate)              ! 13 accuracy
      steps = k
      if (.not. ieee_is_finite(change)) exit
      if (steady .and. change <= eps) exit
    end do
  end subroutine plate_time_steps

  !> True when the list searched within r_cut + skin may have missed a pair that is now
  !> within r_cut: two particles come closer by at most the sum of how far each has moved
  !> since the search, so the list holds while the two largest displacements of the fluid
  !> add up to at most the skin, $d_1 + d_2 \le s$ (Verlet's list; the test of half the skin
  !> for every particle, $2 d_1 \le s$, is the cruder form of it). The walls do not move
  !> but along themselves; a gate lifted by `lift` since the search moves its particles
  !> that far, and counts as a third displacement: $d_1 + \max(d_2, lift) \le s$. In a
  !> periodic direction a displacement is to the nearest image (a particle that came back
  !> through the opposite side has moved by what it travelled, not by the period).
  pure logical function moved_beyond(x, x_listed, skin, lift, period) result(moved)
    real(dp), contiguous, intent(in) :: x(:, :), x_listed(:, :)
    real(dp), intent(in) :: skin                     !< the list's skin beyond r_cut, m
    real(dp), intent(in) :: lift                     !< the gate's lift since the search, m
    real(dp), contiguous, intent(in) :: period(:)    !< L per direction (0: not periodic)
    real(dp) :: first, second, d2, per(size(x, 1)), inv(size(x, 1))
    integer :: a
    call periodic_factors(size(x, 1), per, inv, period)
    first = 0.0_dp   ! the two largest squared displacements
    second = 0.0_dp
    do a = 1, size(x, 2)
      d2 = sum(periodic_image(x(:, a) - x_listed(:, a), per, inv)**2)
      if (.not. d2 <= first) then  ! a NaN position lands here, and searches again
        second = first
        first = d2
      else if (d2 > second) then
        second = d2
      end if
    end do
    moved = .not. sqrt(first) + max(sqrt(second), abs(lift)) <= skin
  end function moved_beyond

  !> The loop of Fig. 8 for a fluid, up to s%n_steps steps in one call, each step as the
  !> loop takes it one at a time: 11 the time step (`cfl_time_step`, or a fixed one),
  !> 3 the pair list (searched again only when a particle has moved more than half the
  !> skin since the last search: a Verlet list), the integrator (`leapfrog`, or
  !> `predictor` and `predictor_corrector`) with steps 2 to 10 (sph_momentum::fluid_rates)
  !> where its scheme needs them, the particle shifting, and the deepest particle behind a
  !> wall plane. It stops early when the run reaches t_end, when t reaches t_output (a
  !> snapshot is due) or before a step whose time step is not finite (or, with s%check,
  !> below dt_floor): `y%stopped` says which.
  !> `stepper` is the integrator's state, (2 dim + 1) n_fluid numbers: the leap-frog's
  !> v^(n-1/2) (dim n_fluid) and rho^(n-1/2) (n_fluid), or the predictor-corrector's X, rho
  !> and v at the step's start, in that order.
  !> Not pure: it reads the clock, to book the time of the search, of the rates and of the
  !> rest (y%seconds). y%ran says which terms the evaluations computed (sph_terms' rows).
  !> `kept` is the pair list from the call before (kept%listed false: none yet), kept for
  !> the next: the skin's test decides when it is searched again, not the call's length.
  subroutine fluid_time_steps(s, walls, x, v, m, rho, p, dvdt, drhodt, stepper, y, kept, status)
    type(fluid_setup), intent(in) :: s                  !< the run's constants and switches
    type(planes_t), intent(in) :: walls                 !< the walls as planes
    real(dp), contiguous, intent(inout) :: x(:, :), v(:, :), m(:), rho(:), p(:)  !< all particles
    real(dp), contiguous, intent(inout) :: dvdt(:, :), drhodt(:)  !< the last rates
    real(dp), contiguous, target, intent(inout) :: stepper(:)     !< the integrator's state
    type(loop_tally), intent(inout) :: y                !< the run's counters
    type(kept_list), intent(inout) :: kept              !< the pair list, kept across calls
    integer, intent(out) :: status                      !< from the search or the rates
    real(dp), allocatable :: v_visc(:, :)               ! work
    real(dp), pointer :: v_half(:, :), rho_half(:), v_start(:, :)
    logical :: ran_now(n_terms)
    integer :: k, limit, nf, dim
    integer(int64) :: tick0, tick1, rate
    real(dp) :: dt, largest_shift, power(n_budget), e_before(3), e_after(3)
    nf = s%n_fluid
    dim = size(x, 1)
    v_half(1:dim, 1:nf) => stepper(1:dim * nf)                    ! or X at the step's start
    rho_half(1:nf) => stepper(dim * nf + 1:(dim + 1) * nf)        ! or rho at the step's start
    v_start(1:dim, 1:nf) => stepper((dim + 1) * nf + 1:(2 * dim + 1) * nf)
    y%n_surface = 0
    y%stopped = stop_steps
    status = status_ok
    if (kept%listed) then  ! a list of these particles (x_listed is set, to size, by a search)
      if (.not. allocated(kept%x_listed)) then
        kept%listed = .false.
      else
        kept%listed = size(kept%x_listed, 1) == dim .and. size(kept%x_listed, 2) == nf
      end if
    end if
    allocate (v_visc(dim, size(x, 2)))
    y%dt_taken = 0.0_dp
    call system_clock(tick0, rate)
    do k = 1, s%n_steps
      ! 11 the time step, from the rates of the last evaluation
      if (s%fixed_dt > 0.0_dp) then
        dt = s%fixed_dt
        limit = 0
      else
        call cfl_time_step(s%courant, s%h, s%c0, s%nu_cfl, v(:, :nf), dvdt(:, :nf), dt, limit)
      end if
      if (.not. dt == dt .or. (s%check .and. .not. dt >= s%dt_floor)) then
        y%stopped = stop_bad_dt             ! step 13 names what went bad; nothing taken
        y%dt_taken = dt
        exit
      end if
      y%dt_limits(limit) = y%dt_limits(limit) + 1
      y%dt_range = [min(y%dt_range(1), dt), max(y%dt_range(2), dt)]
      dt = min(dt, s%t_end - y%t)
      if (s%leapfrog) then
        call move_gate(y%t)
        call evaluate()
        if (status /= status_ok) return
        call leapfrog(dt, s%integrate_density, walls, x(:, :nf), v(:, :nf), dvdt(:, :nf), &
                      rho(:nf), drhodt(:nf), v_half, rho_half, y%dt_prev, y%started, y%bounces)
      else
        call predictor(dt, s%integrate_density, walls, x(:, :nf), v(:, :nf), dvdt(:, :nf), &
                       rho(:nf), drhodt(:nf), v_half, v_start, rho_half, y%bounces)
        call move_gate(y%t + 0.5_dp * dt)
        call evaluate()
        if (status /= status_ok) return
        call predictor_corrector(dt, s%integrate_density, walls, x(:, :nf), v(:, :nf), &
                                 dvdt(:, :nf), rho(:nf), drhodt(:nf), v_half, v_start, &
                                 rho_half, y%bounces)
      end if
      y%work = y%work + power * dt            ! the shifting's entry has no power: 0
      ! the particle shifting (Lind et al. 2012; sph_shifting), on a list that is still valid
      if (s%switch(sw_shifting)) then
        call listed_pairs()
        if (status /= status_ok) return
        call fluid_energy(nf, s%g_body(:dim), x, v, m, rho, s%rho0, s%b, s%gamma, e_before(1), &
                          e_before(2), e_before(3), s%omega2)
        if (s%leapfrog) then
          call particle_shifting(s%kernel_id, nf, s%h, s%shift, x(:, :s%n_sph), v(:, :s%n_sph), &
                                 m, rho, kept%store%pair_i(:kept%store%n_near), &
                                 kept%store%pair_j(:kept%store%n_near), s%period(:dim), &
                                 largest_shift, y%n_surface, status, v_half, rho_half)
        else
          call particle_shifting(s%kernel_id, nf, s%h, s%shift, x(:, :s%n_sph), v(:, :s%n_sph), &
                                 m, rho, kept%store%pair_i(:kept%store%n_near), &
                                 kept%store%pair_j(:kept%store%n_near), s%period(:dim), &
                                 largest_shift, y%n_surface, status)
        end if
        if (status /= status_ok) return
        call fluid_energy(nf, s%g_body(:dim), x, v, m, rho, s%rho0, s%b, s%gamma, e_after(1), &
                          e_after(2), e_after(3), s%omega2)
        y%work(b_shifting) = y%work(b_shifting) + sum(e_after) - sum(e_before)
        y%ran(t_shifting) = .true.
      end if
      ! 2 periodic directions: a fluid particle that left the box comes back through the
      !   opposite side (the kept pair list stays valid: pairs see the nearest image)
      call wrap_periodic(s%period(:dim), x(:, :nf))
      y%step = y%step + 1
      y%t = y%t + dt
      call move_gate(y%t)                   ! the state at t: the gate where its law puts it
      y%dt_taken = dt
      y%pair_steps = y%pair_steps + real(y%n_pairs, dp)
      y%penetration = max(y%penetration, plane_depth(walls%normal, walls%offset, x(:, :nf)))
      if (.not. y%t < s%t_end - 1.0e-12_dp) then
        y%stopped = stop_end
        exit
      end if
      if (.not. y%t < s%t_output - 1.0e-12_dp) then
        y%stopped = stop_output
        exit
      end if
    end do
    call system_clock(tick1)
    y%seconds(3) = y%seconds(3) + real(tick1 - tick0, dp) / real(rate, dp)
  contains
    !> Steps 3, then 2 and 4 to 10: the search (timed in seconds(1)) and the rates
    !> (seconds(2)), the time of both taken out of the rest (seconds(3)).
    subroutine evaluate()
      integer(int64) :: e0, e1, e2
      integer :: top, within, far
      call system_clock(e0)
      call listed_pairs()
      if (status /= status_ok) return
      call system_clock(e1)
      associate (list => kept%store)
        top = size(list%pair_i)  ! allocated by the first search above
        far = top - list%n_far   ! the contour's pairs begin after it
        call fluid_rates(s, x, v, m, rho, p, list%pair_i(:list%n_near), &
                         list%pair_j(:list%n_near), list%n_inner, &
                         list%pair_i(far + 1:far + kept%n_lj), &
                         list%pair_j(far + 1:far + kept%n_lj), &
                         list%w(:list%n_near), list%f(:list%n_near), dvdt, drhodt, v_visc, &
                         ran_now, within, status, power)
      end associate
      call system_clock(e2)
      y%seconds(1) = y%seconds(1) + real(e1 - e0, dp) / real(rate, dp)
      y%seconds(2) = y%seconds(2) + real(e2 - e1, dp) / real(rate, dp)
      y%seconds(3) = y%seconds(3) - real(e2 - e0, dp) / real(rate, dp)
      y%ran = y%ran .or. ran_now
      y%n_pairs = within
      y%n_lj = kept%n_lj
    end subroutine evaluate

    !> 3 the pair list, searched within r_cut + skin; kept while the two largest
    !> displacements of the fluid since add up to at most the skin (a pair then cannot
    !> have come closer than r_cut unseen; `moved_beyond`, with the gate's lift), from
    !> step to step and from call to call. The walls move along themselves only (a
    !> lattice that stays the same).
    subroutine listed_pairs()
      integer :: top
      if (kept%listed) then
        if (.not. moved_beyond(x(:, :nf), kept%x_listed, s%skin, y%lifted - kept%lift_listed, &
                               s%period(:dim))) return
      end if
      call search_pairs(kept%store, s%grid, x(:, :s%n_searched), s%r_cut + s%skin, nf, &
                        s%n_sph, status, s%period(:dim))
      kept%listed = status == status_ok
      if (status /= status_ok) return
      y%searches = y%searches + 1
      kept%x_listed = x(:, :nf)
      kept%lift_listed = y%lifted
      associate (list => kept%store)
        top = size(list%pair_i)  ! the search may have grown the list
        ! the contour's pairs within the Lennard-Jones force's reach, r0 + skin
        call lennard_jones_candidates(x, s%lj_r0 + s%skin, list%pair_i(top - list%n_far + 1:), &
                                      list%pair_j(top - list%n_far + 1:), kept%n_lj, &
                                      s%period(:dim))
      end associate
    end subroutine listed_pairs

    !> The gate's particles where its law puts them at time t_now, with its velocity.
    subroutine move_gate(t_now)
      real(dp), intent(in) :: t_now
      real(dp) :: lift, lift_rate
      if (s%gate(1) == 0) return
      call gate_lift(s%gate_law, s%gate_scale(1), s%gate_scale(2), s%gate_scale(3), s%gate_top, &
                     t_now, lift, lift_rate)
      x(dim, s%gate(1):s%gate(2)) = x(dim, s%gate(1):s%gate(2)) + (lift - y%lifted)
      v(:, s%gate(1):s%gate(2)) = 0.0_dp
      v(dim, s%gate(1):s%gate(2)) = lift_rate
      y%lifted = lift
    end subroutine move_gate
  end subroutine fluid_time_steps

end module sph_loops
