! A measuring stick, not part of the package: the dam break's pair sums (continuity,
! its density diffusion less the hydrostatic part, the pressure gradient of Eq. 6 and
! Monaghan's artificial viscosity, Wendland's kernel in 2D) in one loop written for
! this one case alone: no switches, no kernel choice, two components, the kernel's
! factor F = -5 alpha_d (1 - R/2)^3 / h^2 without a division. The formulas repeat the
! package's pair functions on purpose; this loop only says how fast such a pass can be.
!
!   floor_pass STATE_DIR DIFFUSION(0|1) REPEAT
!
! reads the state that benchmarks/bench_floor.py writes (little-endian binaries) and
! prints the best time of REPEAT passes in microseconds, the pairs within the support and a
! checksum.
program floor_pass
  implicit none
  integer, parameter :: dp = kind(1.0d0)
  integer :: sizes(3), n, n_fluid, n_pairs, k, a, b, rep, repeat, n_within
  real(dp) :: par(8), h, c0, rho0, b_tait, gamma, av_alpha, delta, g_y
  real(dp), allocatable :: x(:, :), v(:, :), m(:), rho(:), p(:), q(:, :), c2(:)
  real(dp), allocatable :: acc_c(:), acc_d(:), acc_p(:, :), acc_av(:, :)
  integer, allocatable :: pair_i(:), pair_j(:)
  real(dp) :: dx_, dy_, r2, rr, s, fk, vx, coeff, alpha, inv_h, r2_support, tc, td, sp, pf
  real(dp) :: mu, drho_h, tx, ty, best
  integer(8) :: t0, t1, rate
  logical :: diffusion
  character(len=512) :: dir, arg

  call get_command_argument(1, dir)
  call get_command_argument(2, arg)
  diffusion = trim(arg) == "1"
  call get_command_argument(3, arg)
  read (arg, *) repeat
  call read_ints(trim(dir)//"/sizes", sizes)
  n = sizes(1)
  n_fluid = sizes(2)
  n_pairs = sizes(3)
  allocate (x(2, n), v(2, n), m(n), rho(n), p(n), q(8, n), c2(n), acc_c(n), acc_d(n), &
            acc_p(2, n), acc_av(2, n), pair_i(n_pairs), pair_j(n_pairs))
  call read_reals(trim(dir)//"/x", x)
  call read_reals(trim(dir)//"/v", v)
  call read_reals(trim(dir)//"/m", m)
  call read_reals(trim(dir)//"/rho", rho)
  call read_reals(trim(dir)//"/p", p)
  call read_reals(trim(dir)//"/par", par)
  call read_ints(trim(dir)//"/pair_i", pair_i)
  call read_ints(trim(dir)//"/pair_j", pair_j)
  h = par(1)
  c0 = par(2)
  rho0 = par(3)
  b_tait = par(4)
  gamma = par(5)
  av_alpha = par(6)
  delta = par(7)
  g_y = par(8)
  alpha = 7.0_dp / (4.0_dp * acos(-1.0_dp)) / h**2
  inv_h = 1.0_dp / h
  r2_support = (2.0_dp * h)**2
  coeff = 2.0_dp * delta * h * c0
  best = huge(1.0_dp)
  do rep = 1, repeat
    call system_clock(t0, rate)
    do a = 1, n
      q(1:2, a) = x(:, a)
      q(3:4, a) = v(:, a)
      q(5, a) = m(a)
      q(6, a) = rho(a)
      q(7, a) = p(a) / rho(a)**2
      q(8, a) = m(a) / rho(a)
    end do
    c2 = 0.0_dp
    if (diffusion) c2(:n_fluid) = c0**2 * (rho(:n_fluid) / rho0)**(gamma - 1.0_dp)
    acc_c = 0.0_dp
    acc_d = 0.0_dp
    acc_p = 0.0_dp
    acc_av = 0.0_dp
    n_within = 0
    do k = 1, n_pairs
      a = pair_i(k)
      b = pair_j(k)
      dx_ = q(1, a) - q(1, b)
      dy_ = q(2, a) - q(2, b)
      r2 = dx_ * dx_ + dy_ * dy_
      if (r2 >= r2_support) cycle
      n_within = n_within + 1
      rr = sqrt(r2) * inv_h
      s = 1.0_dp - 0.5_dp * rr
      fk = -5.0_dp * alpha * inv_h * inv_h * s * s * s
      vx = (q(3, a) - q(3, b)) * dx_ + (q(4, a) - q(4, b)) * dy_
      tc = vx * fk
      acc_c(a) = acc_c(a) + q(5, b) * tc
      acc_c(b) = acc_c(b) + q(5, a) * tc
      if (diffusion .and. b <= n_fluid) then
        drho_h = (q(6, a) + q(6, b)) * g_y * dy_ / (c2(a) + c2(b))
        td = coeff * ((q(6, a) - q(6, b)) - drho_h) * fk
        acc_d(a) = acc_d(a) + q(8, b) * td
        acc_d(b) = acc_d(b) - q(8, a) * td
      end if
      ! the pressure's and the viscosity's scatters are written out, not called: a contained
      ! routine for them made this loop 30 % slower (gfortran 12), and it is the fastest
      ! loop these sums are measured against
      sp = (q(7, a) + q(7, b)) * fk
      tx = sp * dx_
      ty = sp * dy_
      acc_p(1, a) = acc_p(1, a) - q(5, b) * tx
      acc_p(2, a) = acc_p(2, a) - q(5, b) * ty
      acc_p(1, b) = acc_p(1, b) + q(5, a) * tx
      acc_p(2, b) = acc_p(2, b) + q(5, a) * ty
      mu = min(vx, 0.0_dp) * h / (r2 + 0.01_dp * h * h)
      pf = -av_alpha * c0 * mu / (0.5_dp * (q(6, a) + q(6, b))) * fk
      tx = pf * dx_
      ty = pf * dy_
      acc_av(1, a) = acc_av(1, a) - q(5, b) * tx
      acc_av(2, a) = acc_av(2, a) - q(5, b) * ty
      acc_av(1, b) = acc_av(1, b) + q(5, a) * tx
      acc_av(2, b) = acc_av(2, b) + q(5, a) * ty
    end do
    call system_clock(t1)
    best = min(best, real(t1 - t0, dp) / real(rate, dp))
  end do
  print '(f12.2, 1x, i10, 1x, es24.16)', best * 1.0e6_dp, n_within, &
    sum(acc_c(:n_fluid)) + sum(acc_p(:, :n_fluid))

contains

  subroutine read_reals(path, values)
    character(len=*), intent(in) :: path
    real(dp), intent(out) :: values(..)
    integer :: unit
    open (newunit=unit, file=path, access="stream", form="unformatted", status="old")
    select rank (values)
    rank (1)
      read (unit) values
    rank (2)
      read (unit) values
    end select
    close (unit)
  end subroutine read_reals

  subroutine read_ints(path, values)
    character(len=*), intent(in) :: path
    integer, intent(out) :: values(:)
    integer :: unit
    open (newunit=unit, file=path, access="stream", form="unformatted", status="old")
    read (unit) values
    close (unit)
  end subroutine read_ints
end program floor_pass
