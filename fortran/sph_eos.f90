!> Stage 4 of the flowchart (Fig. 8), "pressure calculus": the equation of
!> state of the weakly compressible fluid (Section 3, Eq. 8).
module sph_eos
  use sph_kinds, only: dp
  implicit none
  private
  public :: tait_pressure, tait_density, tait_b, sound_speed_squared, tait_elastic_energy

contains

  !> Stiffness B of the Tait equation (Monaghan 1994; Batchelor 2000):
  !> $B = c_0^2 \rho_0 / \gamma$, with c0 the artificial speed of sound, taken
  !> about ten times the largest flow speed so that density varies by ~1 %.
  pure elemental real(dp) function tait_b(rho0, c0, gamma) result(b)
    real(dp), intent(in) :: rho0   !< density at rest, kg/m^3
    real(dp), intent(in) :: c0     !< speed of sound, m/s
    real(dp), intent(in) :: gamma  !< exponent (7 for water)
    b = c0**2 * rho0 / gamma
  end function tait_b

  !> Tait equation of state, Eq. (8):
  !> $P_a = B \left[ (\rho_a/\rho_0)^\gamma - 1 \right]$.
  !> With the modified pressure of Batchelor (Section 5.2) this is the
  !> dynamic part P - P_hydrostatic; otherwise it is the whole pressure.
  pure elemental real(dp) function tait_pressure(rho, rho0, b, gamma) result(p)
    real(dp), intent(in) :: rho    !< density of the particle
    real(dp), intent(in) :: rho0   !< density at rest
    real(dp), intent(in) :: b      !< stiffness B
    real(dp), intent(in) :: gamma  !< exponent
    if (gamma == aint(gamma)) then  ! gamma = 7: a whole power, by multiplications
      p = b * ((rho / rho0)**nint(gamma) - 1.0_dp)
    else
      p = b * ((rho / rho0)**gamma - 1.0_dp)
    end if
  end function tait_pressure

  !> Inverse of Eq. (8): $\rho = \rho_0 (1 + P/B)^{1/\gamma}$; used to set a
  !> still tank in hydrostatic equilibrium and for the wall particles.
  pure elemental real(dp) function tait_density(p, rho0, b, gamma) result(rho)
    real(dp), intent(in) :: p, rho0, b, gamma
    rho = rho0 * max(1.0_dp + p / b, 0.0_dp)**(1.0_dp / gamma)
  end function tait_density

  !> The squared speed of sound of the Tait equation, Eq. (8) differentiated:
  !> $c^2(\rho) = \frac{dP}{d\rho} = \frac{\gamma B}{\rho_0}\left(\frac{\rho}{\rho_0}\right)^{\gamma - 1}$
  !> (c0^2 at rho0). A whole gamma - 1 is a whole power, by multiplications.
  pure elemental real(dp) function sound_speed_squared(rho, rho0, b, gamma) result(c2)
    real(dp), intent(in) :: rho, rho0, b, gamma  !< density; Eq. (8)'s rho0, B, gamma
    if (gamma == aint(gamma)) then
      c2 = gamma * b / rho0 * (rho / rho0)**(nint(gamma) - 1)
    else
      c2 = gamma * b / rho0 * (rho / rho0)**(gamma - 1.0_dp)
    end if
  end function sound_speed_squared

  !> The elastic energy per unit mass that Eq. (8) stores in a particle compressed from
  !> rho0 to rho, the work of its pressure, $e(\rho) = \int_{\rho_0}^{\rho} P/\rho'^2\, d\rho'$
  !> (the energy the continuity equation and the symmetric pressure force of Eq. (6)
  !> exchange with the kinetic energy; Monaghan 1992, sect. 3.2):
  !> $$e(\rho) = \frac{B}{\rho_0}\left[\frac{s^{\gamma - 1} - 1}{\gamma - 1} + \frac{1}{s} - 1\right],
  !>   \qquad s = \rho/\rho_0,$$
  !> zero at rho0 and positive on both sides of it (a stretched particle stores energy too);
  !> at gamma = 1 the first term is its limit, ln s.
  pure elemental real(dp) function tait_elastic_energy(rho, rho0, b, gamma) result(e)
    real(dp), intent(in) :: rho, rho0, b, gamma  !< density; Eq. (8)'s rho0, B, gamma
    real(dp) :: s
    s = rho / rho0
    if (abs(gamma - 1.0_dp) < 1.0e-8_dp) then
      e = b / rho0 * (log(s) + 1.0_dp / s - 1.0_dp)
    else if (gamma == aint(gamma)) then  ! gamma = 7: a whole power, by multiplications
      e = b / rho0 * ((s**(nint(gamma) - 1) - 1.0_dp) / (gamma - 1.0_dp) + 1.0_dp / s - 1.0_dp)
    else
      e = b / rho0 * ((s**(gamma - 1.0_dp) - 1.0_dp) / (gamma - 1.0_dp) + 1.0_dp / s - 1.0_dp)
    end if
  end function tait_elastic_energy

end module sph_eos
