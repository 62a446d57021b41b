!> The numbers of a fluid run, by name: what the time loop and the rates read (the
!> derived types `fluid_setup` and `loop_tally`), and the three plain arrays the facade
!> takes them in (settings, constants, tally), slot by slot.
!>
!> A type does not cross f2py, so the facade takes a run's integers in `settings`, its
!> reals in `constants` and the counters it carries from call to call in `tally`; each slot
!> has a name (`layout_text` lists them, with their meaning), from which the Python side
!> packs and reads them. No caller counts positions.
module sph_setup
  use sph_kinds, only: dp
  use sph_terms, only: n_switches, switch_names, n_budget, n_terms, append_line
  use sph_accuracy, only: bad_position, bad_velocity, bad_acceleration, bad_density, &
                          bad_density_rate, bad_pressure, left_domain, density_deviation
  implicit none
  private
  public :: setup_from, tally_from, tally_into, layout_text

  !> Why sph_loops::fluid_time_steps returned: the steps asked for were taken, the run
  !> reached t_end, a snapshot is due, or the next time step is not finite or below the
  !> floor (not taken: step 13 says which field went bad).
  integer, parameter, public :: stop_steps = 0, stop_end = 1, stop_output = 2, stop_bad_dt = 3

  !> A fluid run's constants, switches and choices, read by the rates and the loop.
  type, public :: fluid_setup
    integer :: kernel_id = 0            !< sph_kernels' identifier
    integer :: n_fluid = 0              !< particles 1 .. n_fluid are fluid
    integer :: n_searched = 0           !< particles 1 .. n_searched are searched
    integer :: n_sph = 0                !< particles 1 .. n_sph enter the SPH sums
    logical :: switch(n_switches) = .false.  !< sph_terms' switches
    logical :: fused = .true.           !< one pass over the pairs (else a loop per term)
    logical :: grid = .true.            !< the cell grid's search (else every pair)
    logical :: leapfrog = .true.        !< Liu & Liu's leap-frog (else the predictor-corrector)
    logical :: integrate_density = .true.  !< rho advanced by Eq. (9)'s rate
    logical :: check = .false.          !< a step below dt_floor stops the loop
    logical :: reflecting = .false.     !< what crosses a wall plane is reflected
    integer :: n_steps = 0              !< the most steps one call takes
    integer :: gate(2) = 0              !< a gate's particles, first and last (0: none)
    integer :: gate_law = 0             !< sph_gate's law
    real(dp) :: h = 0, r_cut = 0        !< smoothing length, support radius k h
    real(dp) :: c0 = 0, rho0 = 0, b = 0, gamma = 1  !< Eq. (8)
    real(dp) :: av_alpha = 0, av_beta = 0  !< the artificial viscosity's
    real(dp) :: nu = 0                  !< kinematic viscosity (the Morris term)
    real(dp) :: nu_cfl = 0              !< the viscosity in the time step's limit
    real(dp) :: delta = 0               !< the density diffusion's delta
    real(dp) :: volume = 0              !< V_w = dx^dim of a wall particle
    real(dp) :: w_self = 0              !< W(0, h)
    real(dp) :: lj_d = 0, lj_r0 = 0     !< the Lennard-Jones strength (m^2/s^2), cut-off (m)
    real(dp) :: eta2_in_h2 = 0.01_dp    !< eta^2 of the Morris term, in h^2
    real(dp) :: omega2 = 0              !< Omega^2 of a central force -Omega^2 X (0: none)
    real(dp) :: g(3) = 0                !< gravity in the walls' extrapolation and the diffusion
    real(dp) :: g_body(3) = 0           !< the body force the fluid feels (sw_gravity)
    real(dp) :: period(3) = 0           !< L per direction (0: not periodic)
    real(dp) :: skin = 0                !< the pair list's skin beyond r_cut, m
    real(dp) :: courant = 0             !< of the acoustic limit
    real(dp) :: fixed_dt = 0            !< a fixed step (0: the CFL condition)
    real(dp) :: dt_floor = 0            !< a step below it stops the loop (with check)
    real(dp) :: t_end = 0, t_output = 0 !< the run's end and the next snapshot, s
    real(dp) :: restitution = 1         !< of a reflection off a plane
    real(dp) :: shift = 0               !< A of the shifting's D = A h^2
    real(dp) :: gate_scale(3) = 1       !< the measured law's length and time scales, a speed
    real(dp) :: gate_top = 0            !< the highest lift, m
  end type fluid_setup

  !> What the loop carries from one call to the next, and what one call reports.
  type, public :: loop_tally
    real(dp) :: t = 0                   !< simulated time, s
    real(dp) :: dt_prev = 0             !< the leap-frog's step before
    logical :: started = .false.        !< the leap-frog's half-step values set
    integer :: step = 0                 !< steps taken by the run
    real(dp) :: dt_taken = 0            !< the last step (this call's)
    integer :: stopped = stop_steps     !< why this call returned
    integer :: n_pairs = 0              !< SPH pairs of the last evaluation
    integer :: n_lj = 0                 !< fluid-contour pairs of the last evaluation
    real(dp) :: pair_steps = 0          !< SPH pairs summed over the run's steps
    real(dp) :: penetration = 0         !< the deepest any particle has been behind a plane, m
    integer :: bounces = 0              !< reflections off the planes
    real(dp) :: lifted = 0              !< a gate's lift now, m
    real(dp) :: dt_range(2) = [huge(1.0_dp), 0.0_dp]  !< the smallest and largest step
    integer :: dt_limits(0:3) = 0       !< steps set by: fixed, acoustic, viscous, force
    real(dp) :: seconds(3) = 0          !< this call's: search, rates, the rest
    integer :: n_surface = 0            !< not shifted at the last step (free surface)
    real(dp) :: work(n_budget) = 0      !< the energy budget's work, accumulated, J
    logical :: ran(n_terms) = .false.   !< the terms this call evaluated
    integer :: searches = 0             !< searches of the pair list so far
  end type loop_tally

  ! ------------------------------------------------------------------ the slots
  !> settings (integer), one slot each, then the switches in sph_terms' order
  integer, parameter, public :: s_kernel_id = 1, s_n_searched = 2, s_n_sph = 3, s_fused = 4, &
    s_grid = 5, s_leapfrog = 6, s_integrate_density = 7, s_check = 8, s_reflecting = 9, &
    s_n_steps = 10, s_gate = 11, s_gate_law = 13, s_n_pairs = 14, s_n_lj = 15, s_switch = 16
  integer, parameter, public :: n_settings = s_switch + n_switches - 1
  !> constants (real)
  integer, parameter, public :: k_h = 1, k_r_cut = 2, k_c0 = 3, k_rho0 = 4, k_b = 5, &
    k_gamma = 6, k_av_alpha = 7, k_av_beta = 8, k_nu = 9, k_nu_cfl = 10, k_delta = 11, &
    k_volume = 12, k_w_self = 13, k_lj_d = 14, k_lj_r0 = 15, k_eta2_in_h2 = 16, k_omega2 = 17, &
    k_skin = 18, k_courant = 19, k_fixed_dt = 20, k_dt_floor = 21, k_t_end = 22, &
    k_t_output = 23, k_restitution = 24, k_shift = 25, k_gate_top = 26, k_g = 27, &
    k_g_body = 30, k_period = 33, k_gate_scale = 36
  integer, parameter, public :: n_constants = 38
  !> tally (real: a count is a whole number in it)
  integer, parameter, public :: y_t = 1, y_dt_prev = 2, y_started = 3, y_step = 4, &
    y_dt_taken = 5, y_stopped = 6, y_n_pairs = 7, y_n_lj = 8, y_pair_steps = 9, &
    y_penetration = 10, y_bounces = 11, y_lifted = 12, y_dt_range = 13, y_dt_limits = 15, &
    y_seconds = 19, y_n_surface = 22, y_work = 23, y_ran = y_work + n_budget, &
    y_searches = y_ran + n_terms
  integer, parameter, public :: n_tally = y_searches

  !> The slots, for layout_text: array, name, first, length, meaning
  type :: slot
    character(len=8) :: array
    character(len=20) :: name
    integer :: first, length
    character(len=72) :: meaning
    logical :: count = .false.        !< a whole number (a count, a flag, a code)
  end type slot
  type(slot), parameter :: slots(*) = [ &
    slot("setting", "kernel_id", s_kernel_id, 1, "the kernel, sph_kernels' identifier"), &
    slot("setting", "n_searched", s_n_searched, 1, "particles 1 .. n_searched are searched"), &
    slot("setting", "n_sph", s_n_sph, 1, "particles 1 .. n_sph enter the SPH sums"), &
    slot("setting", "fused", s_fused, 1, "1: one pass over the pairs; 0: a loop per term"), &
    slot("setting", "grid", s_grid, 1, "1: the cell grid's search; 0: every pair tested"), &
    slot("setting", "leapfrog", s_leapfrog, 1, "1: the leap-frog; 0: the predictor-corrector"), &
    slot("setting", "integrate_density", s_integrate_density, 1, &
         "1: rho advanced by the rate of Eq. (9)"), &
    slot("setting", "check", s_check, 1, "1: a step below dt_floor stops the loop"), &
    slot("setting", "reflecting", s_reflecting, 1, "1: what crosses a wall plane is reflected"), &
    slot("setting", "n_steps", s_n_steps, 1, "the most steps this call takes"), &
    slot("setting", "gate", s_gate, 2, "a gate's first and last particle (0 0: none)"), &
    slot("setting", "gate_law", s_gate_law, 1, "sph_gate's law of its lift"), &
    slot("setting", "n_pairs", s_n_pairs, 1, "pairs given: SPH pairs first"), &
    slot("setting", "n_lj", s_n_lj, 1, "pairs given: the fluid-contour ones last"), &
    slot("constant", "h", k_h, 1, "smoothing length, m"), &
    slot("constant", "r_cut", k_r_cut, 1, "support radius k h, m"), &
    slot("constant", "c0", k_c0, 1, "sound speed of Eq. (8), m/s"), &
    slot("constant", "rho0", k_rho0, 1, "density at rest, kg/m^3"), &
    slot("constant", "b", k_b, 1, "B of Eq. (8), Pa"), &
    slot("constant", "gamma", k_gamma, 1, "exponent of Eq. (8)"), &
    slot("constant", "av_alpha", k_av_alpha, 1, "alpha of the artificial viscosity"), &
    slot("constant", "av_beta", k_av_beta, 1, "beta of the artificial viscosity"), &
    slot("constant", "nu", k_nu, 1, "kinematic viscosity of the Morris term, m^2/s"), &
    slot("constant", "nu_cfl", k_nu_cfl, 1, "the viscosity in the time step's limit, m^2/s"), &
    slot("constant", "delta", k_delta, 1, "delta of the density diffusion"), &
    slot("constant", "volume", k_volume, 1, "V_w of a type II wall particle, m^dim"), &
    slot("constant", "w_self", k_w_self, 1, "W(0, h), a particle's own term of Eq. (4)"), &
    slot("constant", "lj_d", k_lj_d, 1, "D of the Lennard-Jones force, m^2/s^2"), &
    slot("constant", "lj_r0", k_lj_r0, 1, "cut-off r0 of the Lennard-Jones force, m"), &
    slot("constant", "eta2_in_h2", k_eta2_in_h2, 1, "eta^2 of the Morris term, in h^2"), &
    slot("constant", "omega2", k_omega2, 1, "Omega^2 of a central force -Omega^2 X, 1/s^2"), &
    slot("constant", "skin", k_skin, 1, "the pair list's skin beyond r_cut, m"), &
    slot("constant", "courant", k_courant, 1, "Courant number of the acoustic limit"), &
    slot("constant", "fixed_dt", k_fixed_dt, 1, "a fixed time step, s (0: the CFL condition)"), &
    slot("constant", "dt_floor", k_dt_floor, 1, "a step below it stops the loop (check), s"), &
    slot("constant", "t_end", k_t_end, 1, "the run's end, s"), &
    slot("constant", "t_output", k_t_output, 1, "the next snapshot's time, s"), &
    slot("constant", "restitution", k_restitution, 1, "e of a reflection off a plane"), &
    slot("constant", "shift", k_shift, 1, "A of the particle shifting's D = A h^2"), &
    slot("constant", "gate_top", k_gate_top, 1, "a gate's highest lift, m"), &
    slot("constant", "g", k_g, 3, "gravity in the walls' state and the diffusion, m/s^2"), &
    slot("constant", "g_body", k_g_body, 3, "the body force on the fluid, m/s^2"), &
    slot("constant", "period", k_period, 3, "L per direction, m (0: not periodic)"), &
    slot("constant", "gate_scale", k_gate_scale, 3, &
         "the measured lift's length and time scales, a constant lift's speed"), &
    slot("tally", "t", y_t, 1, "simulated time, s"), &
    slot("tally", "dt_prev", y_dt_prev, 1, "the leap-frog's step before, s"), &
    slot("tally", "started", y_started, 1, "1: the leap-frog's half-step values are set", .true.), &
    slot("tally", "step", y_step, 1, "steps taken by the run", .true.), &
    slot("tally", "dt_taken", y_dt_taken, 1, "this call's last step, s"), &
    slot("tally", "stopped", y_stopped, 1, "why this call returned (a stop code)", .true.), &
    slot("tally", "n_pairs", y_n_pairs, 1, "SPH pairs within the support, last evaluation", &
         .true.), &
    slot("tally", "n_lj", y_n_lj, 1, "fluid-contour pairs of the last evaluation", .true.), &
    slot("tally", "pair_steps", y_pair_steps, 1, "SPH pairs summed over the run's steps"), &
    slot("tally", "penetration", y_penetration, 1, "the deepest behind a wall plane so far, m"), &
    slot("tally", "bounces", y_bounces, 1, "reflections off the wall planes so far", .true.), &
    slot("tally", "lifted", y_lifted, 1, "a gate's lift now, m"), &
    slot("tally", "dt_range", y_dt_range, 2, "the smallest and the largest step so far, s"), &
    slot("tally", "dt_limits", y_dt_limits, 4, "steps set by: fixed dt, acoustic, viscous, force", &
         .true.), &
    slot("tally", "seconds", y_seconds, 3, "this call's seconds: search, rates, the rest"), &
    slot("tally", "n_surface", y_n_surface, 1, "particles the last shifting left alone", .true.), &
    slot("tally", "work", y_work, n_budget, "the energy budget's work so far, J (its entries)"), &
    slot("tally", "ran", y_ran, n_terms, "1 for each term this call evaluated (the term rows)", &
         .true.), &
    slot("tally", "searches", y_searches, 1, "searches of the pair list so far", .true.) &
    ]

contains

  !> The setup of a run from the facade's arrays (and n_fluid, the size the facade has).
  pure function setup_from(n_fluid, settings, constants) result(s)
    integer, intent(in) :: n_fluid
    integer, intent(in) :: settings(n_settings)
    real(dp), intent(in) :: constants(n_constants)
    type(fluid_setup) :: s
    s%n_fluid = n_fluid
    s%kernel_id = settings(s_kernel_id)
    s%n_searched = settings(s_n_searched)
    s%n_sph = settings(s_n_sph)
    s%fused = settings(s_fused) /= 0
    s%grid = settings(s_grid) /= 0
    s%leapfrog = settings(s_leapfrog) /= 0
    s%integrate_density = settings(s_integrate_density) /= 0
    s%check = settings(s_check) /= 0
    s%reflecting = settings(s_reflecting) /= 0
    s%n_steps = settings(s_n_steps)
    s%gate = settings(s_gate:s_gate + 1)
    s%gate_law = settings(s_gate_law)
    s%switch = settings(s_switch:s_switch + n_switches - 1) /= 0
    s%h = constants(k_h)
    s%r_cut = constants(k_r_cut)
    s%c0 = constants(k_c0)
    s%rho0 = constants(k_rho0)
    s%b = constants(k_b)
    s%gamma = constants(k_gamma)
    s%av_alpha = constants(k_av_alpha)
    s%av_beta = constants(k_av_beta)
    s%nu = constants(k_nu)
    s%nu_cfl = constants(k_nu_cfl)
    s%delta = constants(k_delta)
    s%volume = constants(k_volume)
    s%w_self = constants(k_w_self)
    s%lj_d = constants(k_lj_d)
    s%lj_r0 = constants(k_lj_r0)
    s%eta2_in_h2 = constants(k_eta2_in_h2)
    s%omega2 = constants(k_omega2)
    s%skin = constants(k_skin)
    s%courant = constants(k_courant)
    s%fixed_dt = constants(k_fixed_dt)
    s%dt_floor = constants(k_dt_floor)
    s%t_end = constants(k_t_end)
    s%t_output = constants(k_t_output)
    s%restitution = constants(k_restitution)
    s%shift = constants(k_shift)
    s%gate_top = constants(k_gate_top)
    s%g = constants(k_g:k_g + 2)
    s%g_body = constants(k_g_body:k_g_body + 2)
    s%period = constants(k_period:k_period + 2)
    s%gate_scale = constants(k_gate_scale:k_gate_scale + 2)
  end function setup_from

  !> The tally the loop carries, from the facade's array.
  pure function tally_from(tally) result(y)
    real(dp), intent(in) :: tally(n_tally)
    type(loop_tally) :: y
    y%t = tally(y_t)
    y%dt_prev = tally(y_dt_prev)
    y%started = tally(y_started) /= 0.0_dp
    y%step = nint(tally(y_step))
    y%dt_taken = tally(y_dt_taken)
    y%stopped = nint(tally(y_stopped))
    y%n_pairs = nint(tally(y_n_pairs))
    y%n_lj = nint(tally(y_n_lj))
    y%pair_steps = tally(y_pair_steps)
    y%penetration = tally(y_penetration)
    y%bounces = nint(tally(y_bounces))
    y%lifted = tally(y_lifted)
    y%dt_range = tally(y_dt_range:y_dt_range + 1)
    y%dt_limits = nint(tally(y_dt_limits:y_dt_limits + 3))
    y%seconds = tally(y_seconds:y_seconds + 2)
    y%n_surface = nint(tally(y_n_surface))
    y%work = tally(y_work:y_work + n_budget - 1)
    y%ran = tally(y_ran:y_ran + n_terms - 1) /= 0.0_dp
    y%searches = nint(tally(y_searches))
  end function tally_from

  !> The facade's array from the tally.
  pure subroutine tally_into(y, tally)
    type(loop_tally), intent(in) :: y
    real(dp), intent(inout) :: tally(n_tally)
    tally(y_t) = y%t
    tally(y_dt_prev) = y%dt_prev
    tally(y_started) = merge(1.0_dp, 0.0_dp, y%started)
    tally(y_step) = real(y%step, dp)
    tally(y_dt_taken) = y%dt_taken
    tally(y_stopped) = real(y%stopped, dp)
    tally(y_n_pairs) = real(y%n_pairs, dp)
    tally(y_n_lj) = real(y%n_lj, dp)
    tally(y_pair_steps) = y%pair_steps
    tally(y_penetration) = y%penetration
    tally(y_bounces) = real(y%bounces, dp)
    tally(y_lifted) = y%lifted
    tally(y_dt_range:y_dt_range + 1) = y%dt_range
    tally(y_dt_limits:y_dt_limits + 3) = real(y%dt_limits, dp)
    tally(y_seconds:y_seconds + 2) = y%seconds
    tally(y_n_surface) = real(y%n_surface, dp)
    tally(y_work:y_work + n_budget - 1) = y%work
    tally(y_ran:y_ran + n_terms - 1) = merge(1.0_dp, 0.0_dp, y%ran)
    tally(y_searches) = real(y%searches, dp)
  end subroutine tally_into

  !> The slots as lines of text for the Python side, after the term table's: `setting`,
  !> `constant` and `tally` lines (name, first slot, length, `count` or `real`, '|', meaning;
  !> the switches are settings too, by their names), then the codes: `stop NAME CODE` (why the loop
  !> returned) and `found NAME CODE` (what step 13's check found).
  subroutine layout_text(text, length)
    character(len=*), intent(inout) :: text  !< the term table's lines, added to
    integer, intent(inout) :: length         !< characters in text (0: too short)
    character(len=160) :: line
    character(len=20), parameter :: found_names(8) = [character(len=20) :: "position", &
      "velocity", "acceleration", "density", "density_rate", "pressure", "left_domain", &
      "density_deviation"]
    integer, parameter :: found_codes(8) = [bad_position, bad_velocity, bad_acceleration, &
      bad_density, bad_density_rate, bad_pressure, left_domain, density_deviation]
    character(len=12), parameter :: stop_names(0:3) = [character(len=12) :: "steps", "t_end", &
      "output", "bad_dt"]
    integer :: k
    if (length <= 0) return
    do k = 1, size(slots)
      write (line, "(a, 1x, a, 2(1x, i0), 1x, a, ' |', 1x, a)") trim(slots(k)%array), &
        trim(slots(k)%name), slots(k)%first, slots(k)%length, &
        trim(merge("count", "real ", slots(k)%count .or. slots(k)%array == "setting")), &
        trim(slots(k)%meaning)
      call add(line)
    end do
    do k = 1, n_switches
      write (line, "('setting ', a, 2(1x, i0), ' count | a switch of sph_terms')") &
        trim(switch_names(k)), s_switch + k - 1, 1
      call add(line)
    end do
    do k = 0, 3
      write (line, "('stop ', a, 1x, i0)") trim(stop_names(k)), k
      call add(line)
    end do
    do k = 1, size(found_names)
      write (line, "('found ', a, 1x, i0)") trim(found_names(k)), found_codes(k)
      call add(line)
    end do
    if (length < 0) length = 0
  contains
    subroutine add(what)
      character(len=*), intent(in) :: what
      call append_line(text, length, what)
    end subroutine add
  end subroutine layout_text

end module sph_setup
