!> Stage 13 of the flowchart (Fig. 8), "accuracy": decides whether the
!> desired accuracy is reached or another iteration is needed.
module sph_accuracy
  use, intrinsic :: ieee_arithmetic, only: ieee_is_finite
  use sph_kinds, only: dp
  implicit none
  private
  public :: largest_change, check_fluid_state

  !> What check_fluid_state found (0: nothing): a non-finite position, velocity,
  !> acceleration, density, density rate or pressure; a particle outside the domain;
  !> a density too far from rho0.
  integer, parameter, public :: bad_position = 1, bad_velocity = 2, bad_acceleration = 3, &
                                bad_density = 4, bad_density_rate = 5, bad_pressure = 6, &
                                left_domain = 7, density_deviation = 8

contains

  !> Largest change of a quantity over one explicit step, the steady-state test
  !> of the author's heat program: the run stops when
  !> $\max_a |T_a^{m+1} - T_a^m| = \Delta t \max_a |dT_a/dt| \le \varepsilon$.
  !> This is what "steady state at t = 0.431 s" means in Section 5.1.
  !> A NaN rate makes the change NaN, which is never <= eps: a blown-up run
  !> does not pass for a steady one.
  pure real(dp) function largest_change(dt, rate) result(change)
    real(dp), intent(in) :: dt         !< time step, s
    real(dp), intent(in) :: rate(:)    !< dq/dt of the real particles
    real(dp) :: largest
    integer :: a
    largest = 0.0_dp
    do a = 1, size(rate)
      ! a NaN enters (rate /= rate) and then stays: no number compares above it
      if (abs(rate(a)) > largest .or. rate(a) /= rate(a)) largest = abs(rate(a))
    end do
    change = dt * largest
  end function largest_change

  !> Step 13 for a fluid, every few steps (Section 4): the state is still worth
  !> integrating. In order, the first fluid particle with a non-finite position,
  !> velocity, acceleration, density, density rate or pressure; the first outside the
  !> box [x_lo, x_hi] x [y_lo, y_hi]; the particle whose density is farthest from
  !> rho0, when $|\rho_a/\rho_0 - 1|$ exceeds max_deviation. `found` names what
  !> (bad_position ... density_deviation, 0 for nothing) and `particle` which one.
  pure subroutine check_fluid_state(x, v, dvdt, rho, drhodt, p, box, rho0, max_deviation, &
                                    found, particle)
    real(dp), contiguous, intent(in) :: x(:, :), v(:, :), dvdt(:, :)  !< fluid columns (dim, n)
    real(dp), contiguous, intent(in) :: rho(:), drhodt(:), p(:)       !< fluid entries
    real(dp), intent(in) :: box(4)             !< x_lo, x_hi, y_lo, y_hi of the domain
    real(dp), intent(in) :: rho0, max_deviation
    integer, intent(out) :: found, particle    !< what and where (1-based), 0 and 0: none
    integer :: a
    real(dp) :: worst
    found = 0
    particle = 0
    do a = 1, size(rho)
      if (.not. all(ieee_is_finite(x(:, a)))) then
        found = bad_position
      else if (.not. all(ieee_is_finite(v(:, a)))) then
        found = bad_velocity
      else if (.not. all(ieee_is_finite(dvdt(:, a)))) then
        found = bad_acceleration
      end if
      if (found /= 0) exit
    end do
    if (found == 0) then
      do a = 1, size(rho)
        if (.not. ieee_is_finite(rho(a))) then
          found = bad_density
        else if (.not. ieee_is_finite(drhodt(a))) then
          found = bad_density_rate
        else if (.not. ieee_is_finite(p(a))) then
          found = bad_pressure
        end if
        if (found /= 0) exit
      end do
    end if
    if (found /= 0) then
      particle = a
      return
    end if
    do a = 1, size(rho)
      if (x(1, a) < box(1) .or. x(1, a) > box(2) .or. x(2, a) < box(3) .or. &
          x(2, a) > box(4)) then
        found = left_domain
        particle = a
        return
      end if
    end do
    worst = -1.0_dp
    do a = 1, size(rho)
      if (abs(rho(a) / rho0 - 1.0_dp) > worst) then
        worst = abs(rho(a) / rho0 - 1.0_dp)
        particle = a
      end if
    end do
    if (worst > max_deviation) then
      found = density_deviation
    else
      particle = 0
    end if
  end subroutine check_fluid_state

end module sph_accuracy
