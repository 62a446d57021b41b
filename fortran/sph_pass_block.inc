! The body of sph_momentum's pass_block_1d, _2d and _3d (which see): one block of pairs
! of the fused pass. Each of the three declares `nd`, the number of components, as a
! constant and includes this file, so that the compiler unrolls every loop over the
! components; the three are the same code.
    integer, intent(in) :: n, np                      !< particles, pairs
    real(dp), intent(in) :: q(2 * nd + 5, n)           !< the particles' table (see above)
    real(dp), intent(in) :: p(n), v_visc(nd, n)        !< pressures; the Morris term's v
    integer, intent(in) :: pair_i(np), pair_j(np)
    integer, intent(in) :: first, last                !< the block's pairs
    logical, intent(in) :: fluid_pairs                !< fluid with fluid (else with walls)
    type(pass_setup), intent(in) :: c
    real(dp), intent(inout) :: acc_c(n), acc_d(n), acc_p(nd, n), acc_av(nd, n)
    real(dp), intent(inout) :: acc_mv(nd, n), grad_p(nd, n)
    real(dp), intent(inout) :: wp(np)                 !< the walls' power of each pair
    integer, intent(inout) :: n_within
    real(dp), dimension(block_size) :: r2b, wb, fb, vxb, gxb, ra, rb, c2a, c2b, td, pf
    real(dp) :: xb(nd, block_size), xab(nd), r2, vx, gx, fk, term, sp, cm, mass_a, mass_b
    integer :: inside(block_size)
    !> the rows of q after X and v
    integer, parameter :: i_m = 2 * nd + 1, i_rho = 2 * nd + 2, i_pr2 = 2 * nd + 3, &
                          i_vol = 2 * nd + 4, i_c2 = 2 * nd + 5
    integer :: a, bb, d, k, kb, kk, nb, nk
    logical :: do_d, do_av, do_wp
    do_d = c%do_d .and. fluid_pairs        ! between fluid particles only
    do_av = c%do_av .and. fluid_pairs
    do_wp = c%do_wp .and. .not. fluid_pairs
    nb = last - first + 1
    ! (1) the geometry of each pair, and what its factors read of both particles
    do kb = 1, nb
      a = pair_i(first + kb - 1)
      bb = pair_j(first + kb - 1)
      do d = 1, nd
        xab(d) = q(d, a) - q(d, bb)
      end do
      if (c%periodic) xab = periodic_image(xab, c%per(:nd), c%inv(:nd))
      r2 = 0.0_dp
      vx = 0.0_dp   ! v_ab . X_ab
      gx = 0.0_dp   ! g . X_ab
      do d = 1, nd
        r2 = r2 + xab(d)**2
      end do
      do d = 1, nd
        vx = vx + (q(nd + d, a) - q(nd + d, bb)) * xab(d)
        gx = gx + c%g(d) * xab(d)
      end do
      xb(:, kb) = xab
      r2b(kb) = r2
      vxb(kb) = vx
      gxb(kb) = gx
      ra(kb) = q(i_rho, a)
      rb(kb) = q(i_rho, bb)
      c2a(kb) = q(i_c2, a)
      c2b(kb) = q(i_c2, bb)
    end do
    ! (2) 5 the kernels, and the factors with a division
    call block_kernels(c%kernel_id, c%alpha, c%inv_h, r2b(:nb), wb(:nb), fb(:nb))
    if (do_d .and. c%hydro) then                       ! density diffusion, Eq. (9)
      td(:nb) = density_diffusion_pair(c%coeff, ra(:nb), rb(:nb), &
                hydrostatic_density_difference(ra(:nb), rb(:nb), c2a(:nb), c2b(:nb), &
                                               gxb(:nb)), fb(:nb))
    else if (do_d) then
      td(:nb) = density_diffusion_pair(c%coeff, ra(:nb), rb(:nb), 0.0_dp, fb(:nb))
    end if
    if (do_av) pf(:nb) = artificial_viscosity_pair(vxb(:nb), r2b(:nb), ra(:nb), rb(:nb), c%c0, &
                                                   c%av_alpha, c%av_beta, c%h) * fb(:nb)
    ! the pairs within the support, without a branch (a list kept with a skin has about
    ! a quarter beyond it, in no order a branch predictor could learn)
    nk = 0
    do kb = 1, nb
      inside(nk + 1) = kb
      nk = nk + merge(1, 0, r2b(kb) < c%r2_support)
    end do
    n_within = n_within + nk
    ! (3) each term to both particles, pair by pair
    do kk = 1, nk
      kb = inside(kk)
      k = first + kb - 1
      a = pair_i(k)
      bb = pair_j(k)
      fk = fb(kb)
      mass_a = q(i_m, a)
      mass_b = q(i_m, bb)
      if (c%do_c) then                                 ! Eq. (9)
        term = continuity_pair(vxb(kb), fk)
        acc_c(a) = acc_c(a) + mass_b * term
        acc_c(bb) = acc_c(bb) + mass_a * term
      end if
      if (do_d) then                                   ! its diffusion
        acc_d(a) = acc_d(a) + q(i_vol, bb) * td(kb)
        acc_d(bb) = acc_d(bb) - q(i_vol, a) * td(kb)
      end if
      if (c%cspm) then                                 ! the CSPM form of Eq. (6)
        sp = cspm_pressure_pair(p(a), p(bb), fk)
        do d = 1, nd
          grad_p(d, a) = grad_p(d, a) + q(i_vol, bb) * sp * xb(d, kb)
          grad_p(d, bb) = grad_p(d, bb) + q(i_vol, a) * sp * xb(d, kb)
        end do
      else if (c%do_p) then                            ! Eq. (6)
        sp = pressure_pair(q(i_pr2, a), q(i_pr2, bb), fk)
        do d = 1, nd
          term = sp * xb(d, kb)
          acc_p(d, a) = acc_p(d, a) - mass_b * term
          acc_p(d, bb) = acc_p(d, bb) + mass_a * term
        end do
      end if
      if (do_av) then                                  ! artificial viscosity
        do d = 1, nd
          term = pf(kb) * xb(d, kb)
          acc_av(d, a) = acc_av(d, a) - mass_b * term
          acc_av(d, bb) = acc_av(d, bb) + mass_a * term
        end do
      end if
      if (c%do_mv) then                                ! laminar viscosity, Eq. (14)
        cm = morris_pair(c%nu, c%eta2, ra(kb), rb(kb), r2b(kb), fk)
        do d = 1, nd
          acc_mv(d, a) = acc_mv(d, a) + mass_b * cm * (v_visc(d, a) - v_visc(d, bb))
          acc_mv(d, bb) = acc_mv(d, bb) - mass_a * cm * (v_visc(d, a) - v_visc(d, bb))
        end do
      end if
      if (do_wp .and. fk /= 0.0_dp) then               ! the walls' power: v_a . X_aw
        sp = 0.0_dp
        do d = 1, nd
          sp = sp + q(nd + d, a) * xb(d, kb)
        end do
        wp(k) = wall_power_pair(mass_a, mass_b, q(i_pr2, a), q(i_pr2, bb), vxb(kb), sp, fk)
      end if
    end do
