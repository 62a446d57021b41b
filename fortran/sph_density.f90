!> Stage 6 of the flowchart (Fig. 8), "mass conservation equation solution".
!>
!> Pair loops over the list of sph_search: each pair (a, b) adds to both of
!> its particles. `w` and `f` are the pair values W_ab and F_ab = (1/r) dW/dr
!> of sph_kernels::pair_kernels, so grad_a W_ab = X_ab F_ab.
module sph_density
  use sph_kinds, only: dp
  implicit none
  private
  public :: summation_density, continuity_rate, shepard_density

contains

  !> Density by summation, Eq. (4) with A = rho (Liu & Liu 2003, sum_density):
  !> $\rho_a = \sum_b m_b W_{ab}$, the particle itself included with W(0).
  pure subroutine summation_density(m, w_self, pair_i, pair_j, w, rho)
    real(dp), intent(in) :: m(:)          !< masses
    real(dp), intent(in) :: w_self        !< W(0, h)
    integer, intent(in) :: pair_i(:), pair_j(:)
    real(dp), intent(in) :: w(:)          !< W_ab per pair
    real(dp), intent(out) :: rho(:)       !< densities
    integer :: k, a, b
    rho = m * w_self
    do k = 1, size(pair_i)
      a = pair_i(k)
      b = pair_j(k)
      rho(a) = rho(a) + m(b) * w(k)
      rho(b) = rho(b) + m(a) * w(k)
    end do
  end subroutine summation_density

  !> Continuity equation, Eq. (9) (Table 1; Monaghan 1992; Liu & Liu 2003, con_density):
  !> $\frac{d\rho_a}{dt} = \sum_b m_b\, \mathbf{v}_{ab} \cdot \nabla_a W_{ab}$.
  pure subroutine continuity_rate(m, x, v, pair_i, pair_j, f, drhodt)
    real(dp), contiguous, intent(in) :: m(:)          !< masses
    real(dp), contiguous, intent(in) :: x(:, :)       !< positions (dim, n)
    real(dp), contiguous, intent(in) :: v(:, :)       !< velocities (dim, n)
    integer, contiguous, intent(in) :: pair_i(:), pair_j(:)
    real(dp), contiguous, intent(in) :: f(:)          !< F_ab per pair
    real(dp), contiguous, intent(out) :: drhodt(:)    !< d rho / dt
    integer :: k, a, b, d
    real(dp) :: vdotgrad
    drhodt = 0.0_dp
    do k = 1, size(pair_i)
      a = pair_i(k)
      b = pair_j(k)
      ! v_ab . grad_a W_ab = v_ab . X_ab F_ab, the same for b (both factors change sign)
      vdotgrad = 0.0_dp
      do d = 1, size(x, 1)
        vdotgrad = vdotgrad + (v(d, a) - v(d, b)) * (x(d, a) - x(d, b))
      end do
      vdotgrad = vdotgrad * f(k)
      drhodt(a) = drhodt(a) + m(b) * vdotgrad
      drhodt(b) = drhodt(b) + m(a) * vdotgrad
    end do
  end subroutine continuity_rate

  !> CSPM (zeroth order) correction of the density near the walls (Section 4,
  !> step 6; Chen, Beraun & Carney 1999): the kernel is normalised by its own
  !> discrete integral,
  !> $\rho_a = \frac{\sum_b m_b W_{ab}}{\sum_b (m_b/\rho_b) W_{ab}}$
  !> (self included), which is rho0 for a uniform fluid even where the support
  !> is cut by the free surface or a wall.
  pure subroutine shepard_density(m, rho_old, w_self, pair_i, pair_j, w, rho)
    real(dp), intent(in) :: m(:), rho_old(:), w_self
    integer, intent(in) :: pair_i(:), pair_j(:)
    real(dp), intent(in) :: w(:)
    real(dp), intent(out) :: rho(:)
    real(dp), allocatable :: shepard(:)
    integer :: k, a, b
    allocate (shepard(size(m)))
    rho = m * w_self
    shepard = m / rho_old * w_self
    do k = 1, size(pair_i)
      a = pair_i(k)
      b = pair_j(k)
      rho(a) = rho(a) + m(b) * w(k)
      rho(b) = rho(b) + m(a) * w(k)
      shepard(a) = shepard(a) + m(b) / rho_old(b) * w(k)
      shepard(b) = shepard(b) + m(a) / rho_old(a) * w(k)
    end do
    rho = rho / shepard
  end subroutine shepard_density

end module sph_density
