!> Stage 11 of the flowchart (Fig. 8), "temporal integration".
module sph_integration
  use, intrinsic :: ieee_arithmetic, only: ieee_is_finite, ieee_value, ieee_quiet_nan
  use sph_kinds, only: dp
  use sph_boundaries, only: mirror_temperature
  use sph_energy, only: laplacian, temperature_rate
  use sph_accuracy, only: largest_change
  implicit none
  private
  public :: explicit_euler, diffusion_dt_limit, cfl_time_step, plate_time_steps

  !> The safety factors of the viscous and body-force limits of the CFL step
  !> (Morris, Fox & Zhu 1997; Monaghan 1992)
  real(dp), parameter :: viscous_factor = 0.125_dp, force_factor = 0.25_dp

contains

  !> Explicit (forward) Euler step, the scheme of the author's heat program:
  !> $T_a^{m+1} = T_a^m + \Delta t \, (dT_a/dt)^m$.
  !> Only the particles passed in are advanced: the caller passes the real
  !> particles, so virtual ones keep their prescribed values.
  pure subroutine explicit_euler(dt, rate, q)
    real(dp), intent(in) :: dt           !< time step, s
    real(dp), intent(in) :: rate(:)      !< dq/dt
    real(dp), intent(inout) :: q(:)      !< the quantity advanced (same size as rate)
    q = q + dt * rate
  end subroutine explicit_euler

  !> The heat plate's loop of Fig. 10 for up to n_steps steps in one call, each step as
  !> the loop takes it one at a time: 2 the mirrored type II particles
  !> (sph_boundaries::mirror_temperature), 9 the Laplacian of Eq. (13) and
  !> dT/dt = alpha lap T (sph_energy), 11 the explicit Euler step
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

  !> Largest stable time step of the explicit Euler scheme for
  !> dT/dt = alpha lap(T) with the Laplacian of Eq. (13) (the time-step setting
  !> of step 11, Section 4). Eq. (13) reads lap_a = sum_b c_ab (T_a - T_b), so
  !> the step matrix has the diagonal 1 + alpha dt sum_b c_ab and off-diagonals
  !> -alpha dt c_ab. With $D_a = \sum_b |c_{ab}|$, Gershgorin's theorem bounds
  !> the eigenvalues, and the step is stable (and, when every c_ab < 0, keeps
  !> each new T_a a weighted mean of old values: no overshoot) for
  !> $$\Delta t \le \frac{1}{\alpha \max_a D_a}.$$
  !> The maximum runs over the particles that have a neighbour list (the ones
  !> advanced in time).
  pure real(dp) function diffusion_dt_limit(alpha, start, c) result(dt_max)
    real(dp), intent(in) :: alpha          !< diffusivity, m^2/s
    integer, intent(in) :: start(:)        !< row offsets
    real(dp), intent(in) :: c(:)           !< Laplacian weights c_ab per neighbour entry
    real(dp) :: d_max
    integer :: a

    d_max = 0.0_dp
    do a = 1, size(start) - 1
      d_max = max(d_max, sum(abs(c(start(a):start(a + 1) - 1))))
    end do
    dt_max = huge(1.0_dp)
    if (d_max > 0.0_dp .and. alpha > 0.0_dp) dt_max = 1.0_dp / (alpha * d_max)
  end function diffusion_dt_limit

  !> Time step of the weakly compressible fluid from the CFL condition (step 11,
  !> Section 4; Courant et al. 1967; Monaghan 1992; Morris et al. 1997):
  !> $$\Delta t = \min\left( C \frac{h}{c_0 + |\mathbf{v}|_{max}},\ 
  !>   0.125 \frac{h^2}{\nu},\ 0.25 \sqrt{\frac{h}{|\mathbf{a}|_{max}}} \right)$$
  !> the acoustic, viscous and body-force limits, with the Courant number C.
  !> `limit` tells which one set the step (1 acoustic, 2 viscous, 3 force). A non-finite
  !> velocity or acceleration gives dt = NaN, which the time loop refuses (step 13).
  pure subroutine cfl_time_step(courant, h, c0, nu, v, dvdt, dt, limit)
    real(dp), intent(in) :: courant, h, c0, nu
    real(dp), intent(in) :: v(:, :), dvdt(:, :)  !< velocities and accelerations of the fluid
    real(dp), intent(out) :: dt
    integer, intent(out) :: limit
    real(dp) :: v_max, a_max, dt_force, dt_visc
    if (.not. (all(ieee_is_finite(v)) .and. all(ieee_is_finite(dvdt)))) then
      dt = ieee_value(dt, ieee_quiet_nan)  ! maxval skips a NaN: say it, so the loop stops
      limit = 1
      return
    end if
    v_max = sqrt(maxval(sum(v**2, dim=1)))
    a_max = sqrt(maxval(sum(dvdt**2, dim=1)))
    dt = courant * h / (c0 + v_max)
    limit = 1
    if (nu > 0.0_dp) then
      dt_visc = viscous_factor * h**2 / nu
      if (dt_visc < dt) then
        dt = dt_visc
        limit = 2
      end if
    end if
    if (a_max > 0.0_dp) then
      dt_force = force_factor * sqrt(h / a_max)
      if (dt_force < dt) then
        dt = dt_force
        limit = 3
      end if
    end if
  end subroutine cfl_time_step

end module sph_integration
