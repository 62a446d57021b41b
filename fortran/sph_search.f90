!> Stage 3 of the flowchart (Fig. 8), "searching for the neighbouring particles"
!> (Section 3, Figs. 2 and 3).
!>
!> Both searches return the same list of interacting pairs (a, b), a < b,
!> with |X_a - X_b| < r_cut, each pair once. With `n_active`, pairs of two
!> particles beyond n_active (two fixed wall particles) are left out. The caller sizes the pair list;
!> when it is too small the routines go on counting without writing, return
!> `status_overflow` and the number of pairs that a list must hold.
!> With `period`, a direction of period L > 0 is periodic: a pair is within r_cut
!> through its nearest image (sph_boundaries::periodic_image), and the box must be at
!> least 3 r_cut long in that direction (status_bad_argument otherwise).
module sph_search
  use, intrinsic :: iso_fortran_env, only: int64
  use, intrinsic :: ieee_arithmetic, only: ieee_is_finite
  use sph_kinds, only: dp
  use sph_status, only: status_ok, status_overflow, status_bad_argument, status_no_memory, &
                        allocation_status
  use sph_periodic, only: periodic_image, periodic_factors
  implicit none
  private
  public :: direct_search, grid_search, neighbour_lists, split_pairs, search_pairs

  !> A pair list that a time loop keeps from step to step (inside the core only: the
  !> facade passes plain arrays). The SPH pairs are pair_i/pair_j(1 : n_near): the pairs
  !> of two fluid particles first (1 : n_inner), then the fluid's pairs with type II walls;
  !> the pairs beyond the split (fluid with the type I contour) the last n_far entries; w
  !> and f have room for the kernel values of every pair.
  type, public :: pair_store
    integer, allocatable :: pair_i(:), pair_j(:)
    real(dp), allocatable :: w(:), f(:)
    integer :: n_near = 0, n_far = 0, n_inner = 0
  end type pair_store

  !> The most pairs a list may count: its counter and the caller's sizes are 32-bit
  integer(int64), parameter :: max_pairs = int(huge(1), int64)

contains

  !> Direct search (Fig. 3a; Liu & Liu 2003, routine direct_find): every pair
  !> of particles is tested, O(N^2) distance evaluations:
  !> $(a, b) \in \mathcal{P} \iff |X_a - X_b|^2 < r_{cut}^2$.
  pure subroutine direct_search(x, r_cut, pair_i, pair_j, n_pairs, status, n_active, n_split, &
                                n_far, period)
    real(dp), intent(in) :: x(:, :)        !< positions x(dim, n)
    real(dp), intent(in) :: r_cut          !< support radius k*h
    integer, intent(out) :: pair_i(:)      !< first particle of each pair
    integer, intent(out) :: pair_j(:)      !< second particle of each pair (> pair_i)
    integer, intent(out) :: n_pairs        !< pairs found (also when the list overflows)
    integer, intent(out) :: status         !< status_ok, status_overflow or status_bad_argument
    integer, intent(in), optional :: n_active  !< pairs need a particle <= n_active (default: all)
    integer, intent(in), optional :: n_split   !< pairs beyond it at the end (grid_search)
    integer, intent(out), optional :: n_far    !< pairs written at the end
    real(dp), intent(in), optional :: period(:)  !< L per direction (0: not periodic)
    integer :: a, b, n, n_act, split, capacity, slot
    integer(int64) :: counted, far
    real(dp) :: r2_cut, per(size(x, 1)), inv(size(x, 1))

    n = size(x, 2)
    call periodic_factors(size(x, 1), per, inv, period)
    n_pairs = 0
    if (present(n_far)) n_far = 0
    status = status_ok
    if (.not. (r_cut > 0.0_dp .and. r_cut <= huge(r_cut)) .or. .not. all(ieee_is_finite(x))) then
      status = status_bad_argument  ! a NaN or an infinity: no cell, no distance means anything
      return
    end if
    if (any(per > 0.0_dp .and. per < 3.0_dp * r_cut)) then
      status = status_bad_argument  ! a periodic box shorter than 3 r_cut (grid_search's rule)
      return
    end if
    r2_cut = r_cut**2
    n_act = n
    if (present(n_active)) n_act = max(0, min(n, n_active))
    split = n
    if (present(n_split)) split = max(0, min(n, n_split))
    capacity = min(size(pair_i), size(pair_j))
    counted = 0
    far = 0
    do a = 1, n_act
      do b = a + 1, n
        if (sum(periodic_image(x(:, a) - x(:, b), per, inv)**2) < r2_cut) then
          if (counted + far < capacity) then
            slot = int(merge(capacity - far, counted + 1, b > split))
            pair_i(slot) = a
            pair_j(slot) = b
          end if
          if (b > split) then
            far = far + 1
          else
            counted = counted + 1
          end if
        end if
      end do
    end do
    call count_status(counted + far, capacity, n_pairs, status)
    if (status == status_ok) then
      n_pairs = int(counted)
      if (present(n_far)) n_far = int(far)
    end if
  end subroutine direct_search

  !> n_pairs and the status from a 64-bit count of the pairs and the list's room:
  !> status_overflow when the list is too small (n_pairs is then what it needs), and
  !> status_bad_argument when no 32-bit list could hold them (a cloud far too dense).
  pure subroutine count_status(counted, capacity, n_pairs, status)
    integer(int64), intent(in) :: counted   !< the pairs found
    integer, intent(in) :: capacity         !< room in the caller's list
    integer, intent(out) :: n_pairs, status
    status = status_ok
    if (counted > max_pairs) then
      n_pairs = huge(1)
      status = status_bad_argument
    else
      n_pairs = int(counted)
      if (counted > capacity) status = status_overflow
    end if
  end subroutine count_status

  !> Grid search with a cell linked list (Fig. 3b; Liu & Liu 2003, routine
  !> link_list; Monaghan & Lattanzio 1985). Cells have the side r_cut, so the
  !> neighbours of a particle lie in its own cell and the 3^dim - 1 cells
  !> around it: O(N) distance evaluations. Particles are sorted by cell
  !> (a counting sort), then each cell is paired with itself and with the
  !> neighbouring cells of larger index, so that every pair is seen once.
  !> The sort keeps the particles of a cell in ascending order, so a fixed
  !> particle (beyond n_active) is only tested against the active ones, which
  !> come first in every cell; a fixed particle farther than r_cut from the box
  !> around the active ones can meet none of them and is not gridded at all.
  !> With `n_split`, a pair that reaches beyond particle n_split (a fluid particle
  !> with a type I contour particle) is written from the end of the list instead:
  !> the last `n_far` entries, so that the two kinds of pair come apart in one pass.
  !> In a periodic direction (period L) the cells tile [0, L) exactly, nc = floor(L / r_cut)
  !> of them (at least 3, so that a cell's two neighbours are distinct cells), a particle's
  !> cell is that of its position wrapped into [0, L), the cells of either end are
  !> neighbours, and distances are taken between nearest images.
  pure subroutine grid_search(x, r_cut, pair_i, pair_j, n_pairs, status, n_active, n_split, &
                              n_far, period)
    real(dp), intent(in) :: x(:, :)        !< positions x(dim, n)
    real(dp), intent(in) :: r_cut          !< support radius k*h
    integer, intent(out) :: pair_i(:)      !< first particle of each pair
    integer, intent(out) :: pair_j(:)      !< second particle of each pair (> pair_i)
    integer, intent(out) :: n_pairs        !< pairs found (also when the list overflows)
    integer, intent(out) :: status         !< status_ok, status_overflow or status_no_memory
    integer, intent(in), optional :: n_active  !< pairs need a particle <= n_active (default: all)
    integer, intent(in), optional :: n_split   !< pairs beyond it at the end (default: none)
    integer, intent(out), optional :: n_far    !< pairs written at the end
    real(dp), intent(in), optional :: period(:)  !< L per direction (0: not periodic)
    integer :: dim, n, d, a, b, p, q, c, c2, ierr, n_act, capacity, q_end, split, n_in, slot
    integer :: nc(3), ic(3), jc(3), reach(3), ox, oy, oz
    integer(int64) :: counted, far
    real(dp) :: cells
    integer, allocatable :: cell_of(:), first(:), first_fixed(:), order(:)
    real(dp), allocatable :: xs(:, :)
    real(dp) :: x_min(3), x_max(3), lo(3), hi(3), cell_size, r2_cut, size_of(3), xd(3)
    real(dp) :: per(3), inv(3)
    logical :: close, beyond, periodic, wraps(3)
    integer, parameter :: max_cells = 50000000

    dim = size(x, 1)
    n = size(x, 2)
    n_pairs = 0
    if (present(n_far)) n_far = 0
    status = status_ok
    if (.not. (r_cut > 0.0_dp .and. r_cut <= huge(r_cut)) .or. dim < 1 .or. dim > 3 .or. &
        .not. all(ieee_is_finite(x))) then
      status = status_bad_argument  ! a NaN or an infinity has no cell
      return
    end if
    if (n < 2) return
    n_act = n
    if (present(n_active)) n_act = max(0, min(n, n_active))
    if (n_act == 0) return                 ! fixed particles never pair with each other
    split = n
    if (present(n_split)) split = max(0, min(n, n_split))
    r2_cut = r_cut**2
    capacity = min(size(pair_i), size(pair_j))
    counted = 0
    far = 0
    ! Cells a hair larger than r_cut, so that rounding in the cell index can
    ! never put two particles closer than r_cut two cells apart.
    cell_size = r_cut * (1.0_dp + 1.0e-9_dp)
    call periodic_factors(3, per, inv, period)
    per(dim + 1:) = 0.0_dp
    inv(dim + 1:) = 0.0_dp
    wraps = per > 0.0_dp
    periodic = any(wraps)
    if (any(wraps .and. per < 3.0_dp * cell_size)) then
      status = status_bad_argument         ! a periodic box shorter than 3 cells
      return
    end if
    ! the box of the active particles, widened by r_cut: what a fixed one must be in
    lo = 0.0_dp
    hi = 0.0_dp
    do d = 1, dim
      lo(d) = minval(x(d, :n_act)) - cell_size
      hi(d) = maxval(x(d, :n_act)) + cell_size
      if (wraps(d)) then                   ! every position has an image within reach
        lo(d) = -huge(1.0_dp)
        hi(d) = huge(1.0_dp)
      end if
    end do
    allocate (cell_of(n), order(n), stat=ierr)
    if (ierr /= 0) then
      status = status_no_memory
      return
    end if
    x_min = huge(1.0_dp)
    x_max = -huge(1.0_dp)
    n_in = 0
    do a = 1, n
      cell_of(a) = 1
      if (a > n_act) then
        do d = 1, dim
          if (x(d, a) < lo(d) .or. x(d, a) > hi(d)) cell_of(a) = 0  ! out of reach
        end do
      end if
      if (cell_of(a) == 0) cycle
      n_in = n_in + 1
      x_min(1:dim) = min(x_min(1:dim), x(:, a))
      x_max(1:dim) = max(x_max(1:dim), x(:, a))
    end do
    nc = 1
    reach = 0                              ! neighbouring cells only along the dim axes
    cells = 1.0_dp
    size_of = cell_size
    do d = 1, dim                          ! counted in real arithmetic: no integer overflow
      if (wraps(d)) then                   ! whole cells across the period, none shorter
        x_min(d) = 0.0_dp
        x_max(d) = per(d)
        cells = cells * real(floor(per(d) / cell_size), dp)
      else
        cells = cells * ((x_max(d) - x_min(d)) / cell_size + 1.0_dp)
      end if
      reach(d) = 1
    end do
    if (.not. (cells <= real(max_cells, dp))) then
      status = status_bad_argument         ! a cloud spread far too wide for its r_cut
      return
    end if
    do d = 1, dim
      if (wraps(d)) then
        nc(d) = floor(per(d) / cell_size)
        size_of(d) = per(d) / real(nc(d), dp)
      else
        nc(d) = int((x_max(d) - x_min(d)) / cell_size) + 1
      end if
    end do

    allocate (first(nc(1) * nc(2) * nc(3) + 1), stat=ierr)
    if (ierr == 0) allocate (first_fixed(size(first) - 1), xs(3, n_in), stat=ierr)
    if (ierr /= 0) then
      status = status_no_memory
      return
    end if

    ! Counting sort of the gridded particles by cell: first(c) .. first(c+1)-1 index
    ! into `order`, which lists the particles of cell c in ascending order.
    first = 0
    do a = 1, n
      if (cell_of(a) == 0) cycle
      ic = 0
      do d = 1, dim
        xd(d) = x(d, a) - x_min(d)
        if (wraps(d)) xd(d) = modulo(x(d, a), per(d))  ! the image inside [0, L)
        ic(d) = max(0, min(int(xd(d) / size_of(d)), nc(d) - 1))
      end do
      cell_of(a) = 1 + ic(1) + nc(1) * (ic(2) + nc(2) * ic(3))
      first(cell_of(a) + 1) = first(cell_of(a) + 1) + 1
    end do
    first(1) = 1
    do c = 1, size(first) - 1
      first(c + 1) = first(c + 1) + first(c)
    end do
    first_fixed = first(1:size(first) - 1)   ! used as the fill pointer first
    do a = 1, n
      if (cell_of(a) == 0) cycle
      order(first_fixed(cell_of(a))) = a
      first_fixed(cell_of(a)) = first_fixed(cell_of(a)) + 1
    end do
    ! first_fixed(c): where the fixed particles (beyond n_act) of cell c begin
    do c = 1, size(first) - 1
      first_fixed(c) = first(c)
      do while (first_fixed(c) < first(c + 1))
        if (order(first_fixed(c)) > n_act) exit
        first_fixed(c) = first_fixed(c) + 1
      end do
    end do
    ! the positions in cell order, so that the loops below read memory in
    ! sequence, with three components (zero beyond dim) for a fixed-length sum
    xs = 0.0_dp
    do p = 1, n_in
      xs(1:dim, p) = x(:, order(p))
    end do

    do c = 1, size(first) - 1
      if (first(c + 1) == first(c)) cycle
      ic(1) = mod(c - 1, nc(1))
      ic(2) = mod((c - 1) / nc(1), nc(2))
      ic(3) = (c - 1) / (nc(1) * nc(2))
      do oz = -reach(3), reach(3)
        do oy = -reach(2), reach(2)
          do ox = -reach(1), reach(1)
            jc = ic + [ox, oy, oz]
            where (wraps) jc = modulo(jc, nc)    ! the cells of either end are neighbours
            if (any(jc < 0) .or. any(jc >= nc)) cycle
            c2 = 1 + jc(1) + nc(1) * (jc(2) + nc(2) * jc(3))
            if (c2 < c) cycle
            do p = first(c), first(c + 1) - 1
              a = order(p)
              ! an active particle meets everybody in c2, a fixed one the active ones only
              q_end = merge(first(c2 + 1), first_fixed(c2), a <= n_act) - 1
              do q = merge(p + 1, first(c2), c2 == c), q_end
                b = order(q)
                ! The pair is written in its next free place in any case and
                ! counted only when |X_a - X_b| < r_cut: no branch on the
                ! distance for the processor to mispredict. A pair beyond
                ! n_split goes to the free place at the end.
                xd = xs(1:3, p) - xs(1:3, q)
                if (periodic) xd = periodic_image(xd, per, inv)
                close = sum(xd**2) < r2_cut
                beyond = max(a, b) > split
                if (counted + far < capacity) then
                  slot = int(merge(capacity - far, counted + 1, beyond))
                  pair_i(slot) = min(a, b)
                  pair_j(slot) = max(a, b)
                end if
                counted = counted + merge(1, 0, close .and. .not. beyond)
                far = far + merge(1, 0, close .and. beyond)
              end do
            end do
          end do
        end do
      end do
    end do
    call count_status(counted + far, capacity, n_pairs, status)
    if (status == status_ok) then
      n_pairs = int(counted)
      if (present(n_far)) n_far = int(far)
    end if
  end subroutine grid_search

  !> Per-particle neighbour lists from a pair list (compressed rows): the
  !> neighbours of particle a <= n_rows are neighbour(start(a) : start(a+1)-1),
  !> in the order of the pair list. A sum over b at fixed a, as Eq. (13) is
  !> written, then reads neighbour(k) for k in that range. Every pair appears in
  !> the list of each of its particles that is a row. When `neighbour` is too
  !> small, status = status_overflow and start(n_rows+1) - 1 is the size needed.
  pure subroutine neighbour_lists(pair_i, pair_j, n_rows, start, neighbour, status)
    integer, intent(in) :: pair_i(:), pair_j(:)  !< pair list
    integer, intent(in) :: n_rows                !< particles that get a list (1 .. n_rows)
    integer, intent(out) :: start(:)             !< size n_rows + 1
    integer, intent(out) :: neighbour(:)         !< neighbours, row after row
    integer, intent(out) :: status               !< status_ok or status_overflow
    integer :: k, a, b
    integer, allocatable :: fill(:)

    status = status_ok
    if (size(start) /= n_rows + 1 .or. n_rows < 0) then
      status = status_bad_argument
      return
    end if
    ! count the entries of each row, then turn the counts into offsets
    start = 0
    do k = 1, size(pair_i)
      a = pair_i(k)
      b = pair_j(k)
      if (a >= 1 .and. a <= n_rows) start(a + 1) = start(a + 1) + 1
      if (b >= 1 .and. b <= n_rows) start(b + 1) = start(b + 1) + 1
    end do
    start(1) = 1
    do a = 1, n_rows
      start(a + 1) = start(a + 1) + start(a)
    end do
    if (start(n_rows + 1) - 1 > size(neighbour)) then
      status = status_overflow
      return
    end if
    allocate (fill(n_rows), stat=status)
    status = allocation_status(status)
    if (status /= status_ok) return
    fill = start(1:n_rows)
    do k = 1, size(pair_i)
      a = pair_i(k)
      b = pair_j(k)
      if (a >= 1 .and. a <= n_rows) then
        neighbour(fill(a)) = b
        fill(a) = fill(a) + 1
      end if
      if (b >= 1 .and. b <= n_rows) then
        neighbour(fill(b)) = a
        fill(b) = fill(b) + 1
      end if
    end do
  end subroutine neighbour_lists

  !> Reorders a pair list so that the pairs of two particles <= n_first come first,
  !> each group in its original order (a stable partition):
  !> pairs 1 .. n_inner have pair_j <= n_first (pair_i < pair_j), the rest reach beyond.
  !> For type I walls: the SPH sums run over the fluid pairs, the Lennard-Jones
  !> repulsion (sph_external) over the fluid-wall ones.
  pure subroutine split_pairs(n_first, pair_i, pair_j, n_inner, status)
    integer, intent(in) :: n_first                       !< particles 1 .. n_first (the fluid)
    integer, contiguous, intent(inout) :: pair_i(:), pair_j(:)  !< the list, reordered
    integer, intent(out) :: n_inner                      !< pairs with both particles <= n_first
    integer, intent(out) :: status                       !< status_no_memory, or ok
    integer, allocatable :: outer_i(:), outer_j(:)
    integer :: k, n_outer
    n_inner = 0
    allocate (outer_i(size(pair_i)), outer_j(size(pair_i)), stat=status)
    status = allocation_status(status)
    if (status /= status_ok) return
    n_outer = 0
    do k = 1, size(pair_i)
      if (pair_j(k) <= n_first) then
        n_inner = n_inner + 1
        pair_i(n_inner) = pair_i(k)
        pair_j(n_inner) = pair_j(k)
      else
        n_outer = n_outer + 1
        outer_i(n_outer) = pair_i(k)
        outer_j(n_outer) = pair_j(k)
      end if
    end do
    pair_i(n_inner + 1:) = outer_i(1:n_outer)
    pair_j(n_inner + 1:) = outer_j(1:n_outer)
    status = status_ok
  end subroutine split_pairs


  !> Step 3 into a kept list: the grid or the direct search (Fig. 3) of the pairs of
  !> particles 1 .. size(x, 2), pairs of two particles beyond n_active left out and those
  !> reaching beyond n_split written apart (see grid_search). When the list is too small
  !> it is made a quarter larger than the search needs and the search is run again. The
  !> SPH pairs are then split (split_pairs): those of two particles <= n_active (the
  !> fluid's) first, in the order found, then those with a wall, so that the pair loops
  !> take each kind in a loop of its own (sph_momentum's fused pass).
  pure subroutine search_pairs(store, grid, x, r_cut, n_active, n_split, status, period)
    type(pair_store), intent(inout) :: store  !< the list, grown when needed
    logical, intent(in) :: grid               !< the grid search (else the direct one)
    real(dp), intent(in) :: x(:, :)           !< positions (dim, n)
    real(dp), intent(in) :: r_cut             !< support radius k*h
    integer, intent(in) :: n_active, n_split  !< see grid_search
    integer, intent(out) :: status            !< status_ok, bad argument or no memory
    real(dp), intent(in), optional :: period(:)  !< L per direction (0: not periodic)
    integer :: attempt, needed, ierr
    if (.not. allocated(store%pair_i)) call grow(store, 16 * size(x, 2), status)
    do attempt = 1, 2
      if (grid) then
        call grid_search(x, r_cut, store%pair_i, store%pair_j, needed, status, n_active, &
                         n_split, store%n_far, period)
      else
        call direct_search(x, r_cut, store%pair_i, store%pair_j, needed, status, n_active, &
                           n_split, store%n_far, period)
      end if
      if (status /= status_overflow) exit
      call grow(store, needed + needed / 4 + 64, ierr)
      if (ierr /= status_ok) then
        status = ierr
        return
      end if
    end do
    store%n_near = merge(needed, 0, status == status_ok)
    store%n_inner = 0
    if (status /= status_ok) then
      store%n_far = 0
      return
    end if
    call split_pairs(n_active, store%pair_i(:needed), store%pair_j(:needed), store%n_inner, &
                     status)
  end subroutine search_pairs

  pure subroutine grow(store, capacity, status)
    type(pair_store), intent(inout) :: store
    integer, intent(in) :: capacity
    integer, intent(out) :: status
    if (allocated(store%pair_i)) deallocate (store%pair_i, store%pair_j, store%w, store%f)
    allocate (store%pair_i(capacity), store%pair_j(capacity), store%w(capacity), &
              store%f(capacity), stat=status)
    status = allocation_status(status)
  end subroutine grow

end module sph_search
