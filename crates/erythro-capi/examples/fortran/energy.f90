! Energies and forces of a mesh under the paper's model, through erythro's C interface,
! in Fortran 2008 over iso_c_binding.
!
!   energy MESH.ply    prints "n_vertices N", "n_terms K", "energy NAME E" per term,
!                      "total E", then "force I FX FY FZ" per vertex (SI, 17 digits),
!                      then a short relaxation as lines starting with '#'.
!
! Built and compared with the Rust numbers by crates/erythro-capi/examples/check.sh.

!> Interfaces to the functions of erythro.h that this program uses, and a helper that turns
!> a C string into a Fortran one. Positions and forces are real(c_double) arrays of shape
!> (3, n): column-major (3, n) is C's row-major [n][3]. Faces are integer(c_int32_t) (3, f),
!> 0-based like C's uint32_t.
module erythro
  use, intrinsic :: iso_c_binding
  implicit none
  private
  public :: erythro_relax_info, c_string
  public :: erythro_mesh_read, erythro_mesh_n_vertices, erythro_mesh_n_faces
  public :: erythro_mesh_vertices, erythro_mesh_faces, erythro_mesh_free
  public :: erythro_model_new, erythro_model_free, erythro_model_n_terms
  public :: erythro_model_term_name, erythro_model_energy, erythro_model_energy_and_forces
  public :: erythro_relax, erythro_last_error

  integer(c_int), parameter, public :: ERYTHRO_OK = 0

  !> What a relaxation did (erythro_relax_info).
  type, bind(c) :: erythro_relax_info
    integer(c_int64_t) :: steps, n_gradient_evals, n_energy_evals
    real(c_double) :: energy, max_force, initial_max_force
    integer(c_int32_t) :: stop
  end type erythro_relax_info

  interface
    function erythro_mesh_read(path, mesh) result(code) bind(c, name="erythro_mesh_read")
      import :: c_char, c_ptr, c_int
      character(kind=c_char), intent(in) :: path(*)
      type(c_ptr), intent(out) :: mesh
      integer(c_int) :: code
    end function erythro_mesh_read

    function erythro_mesh_n_vertices(mesh) result(n) bind(c, name="erythro_mesh_n_vertices")
      import :: c_ptr, c_size_t
      type(c_ptr), value :: mesh
      integer(c_size_t) :: n
    end function erythro_mesh_n_vertices

    function erythro_mesh_n_faces(mesh) result(n) bind(c, name="erythro_mesh_n_faces")
      import :: c_ptr, c_size_t
      type(c_ptr), value :: mesh
      integer(c_size_t) :: n
    end function erythro_mesh_n_faces

    function erythro_mesh_vertices(mesh, vertices_out, n) result(code) &
        bind(c, name="erythro_mesh_vertices")
      import :: c_ptr, c_double, c_size_t, c_int
      type(c_ptr), value :: mesh
      real(c_double), intent(out) :: vertices_out(*)
      integer(c_size_t), value :: n
      integer(c_int) :: code
    end function erythro_mesh_vertices

    function erythro_mesh_faces(mesh, faces_out, f) result(code) bind(c, name="erythro_mesh_faces")
      import :: c_ptr, c_int32_t, c_size_t, c_int
      type(c_ptr), value :: mesh
      integer(c_int32_t), intent(out) :: faces_out(*)
      integer(c_size_t), value :: f
      integer(c_int) :: code
    end function erythro_mesh_faces

    subroutine erythro_mesh_free(mesh) bind(c, name="erythro_mesh_free")
      import :: c_ptr
      type(c_ptr), value :: mesh
    end subroutine erythro_mesh_free

    !> moduli and reference are C pointers: c_null_ptr for the paper's Table 1 and for the
    !> mesh as its own reference, or c_loc of a bind(c) moduli / a (3, n) array.
    function erythro_model_new(vertices, n_vertices, faces, n_faces, moduli, reference, model) &
        result(code) bind(c, name="erythro_model_new")
      import :: c_ptr, c_double, c_int32_t, c_size_t, c_int
      real(c_double), intent(in) :: vertices(*)
      integer(c_size_t), value :: n_vertices
      integer(c_int32_t), intent(in) :: faces(*)
      integer(c_size_t), value :: n_faces
      type(c_ptr), value :: moduli, reference
      type(c_ptr), intent(out) :: model
      integer(c_int) :: code
    end function erythro_model_new

    subroutine erythro_model_free(model) bind(c, name="erythro_model_free")
      import :: c_ptr
      type(c_ptr), value :: model
    end subroutine erythro_model_free

    function erythro_model_n_terms(model) result(n) bind(c, name="erythro_model_n_terms")
      import :: c_ptr, c_size_t
      type(c_ptr), value :: model
      integer(c_size_t) :: n
    end function erythro_model_n_terms

    function erythro_model_term_name(model, i) result(name) bind(c, name="erythro_model_term_name")
      import :: c_ptr, c_size_t
      type(c_ptr), value :: model
      integer(c_size_t), value :: i
      type(c_ptr) :: name
    end function erythro_model_term_name

    !> energies_out and total_out are C pointers (c_null_ptr to skip either).
    function erythro_model_energy(model, x, n, energies_out, n_energies, total_out) result(code) &
        bind(c, name="erythro_model_energy")
      import :: c_ptr, c_double, c_size_t, c_int
      type(c_ptr), value :: model
      real(c_double), intent(in) :: x(*)
      integer(c_size_t), value :: n
      type(c_ptr), value :: energies_out
      integer(c_size_t), value :: n_energies
      type(c_ptr), value :: total_out
      integer(c_int) :: code
    end function erythro_model_energy

    function erythro_model_energy_and_forces(model, x, n, forces_out, energies_out, n_energies, &
        total_out) result(code) bind(c, name="erythro_model_energy_and_forces")
      import :: c_ptr, c_double, c_size_t, c_int
      type(c_ptr), value :: model
      real(c_double), intent(in) :: x(*)
      integer(c_size_t), value :: n
      real(c_double), intent(out) :: forces_out(*)
      real(c_double), intent(out) :: energies_out(*)
      integer(c_size_t), value :: n_energies
      real(c_double), intent(out) :: total_out
      integer(c_int) :: code
    end function erythro_model_energy_and_forces

    function erythro_relax(model, x_inout, n, method, relative_force_tol, max_steps, info_out) &
        result(code) bind(c, name="erythro_relax")
      import :: c_ptr, c_double, c_size_t, c_char, c_int64_t, c_int, erythro_relax_info
      type(c_ptr), value :: model
      real(c_double), intent(inout) :: x_inout(*)
      integer(c_size_t), value :: n
      character(kind=c_char), intent(in) :: method(*)
      real(c_double), value :: relative_force_tol
      integer(c_int64_t), value :: max_steps
      type(erythro_relax_info), intent(out) :: info_out
      integer(c_int) :: code
    end function erythro_relax

    function erythro_last_error() result(message) bind(c, name="erythro_last_error")
      import :: c_ptr
      type(c_ptr) :: message
    end function erythro_last_error

    function c_strlen(s) result(n) bind(c, name="strlen")
      import :: c_ptr, c_size_t
      type(c_ptr), value :: s
      integer(c_size_t) :: n
    end function c_strlen
  end interface

contains

  !> The text of a NUL-terminated C string; '' for a NULL pointer.
  function c_string(p) result(s)
    type(c_ptr), intent(in) :: p
    character(len=:), allocatable :: s
    character(kind=c_char), pointer :: chars(:)
    integer :: i, n
    if (.not. c_associated(p)) then
      s = ''
      return
    end if
    n = int(c_strlen(p))
    call c_f_pointer(p, chars, [n])
    allocate(character(len=n) :: s)
    do i = 1, n
      s(i:i) = chars(i)
    end do
  end function c_string

end module erythro

program energy
  use, intrinsic :: iso_c_binding
  use erythro
  implicit none
  type(c_ptr) :: mesh, model
  character(len=4096) :: arg
  integer :: length, status
  integer(c_size_t) :: n, f, n_terms, i
  real(c_double), allocatable, target :: x(:, :), forces(:, :), energies(:)
  integer(c_int32_t), allocatable :: faces(:, :)
  real(c_double), target :: total
  type(erythro_relax_info) :: info

  call get_command_argument(1, arg, length, status)
  if (status /= 0 .or. length == 0) then
    write (*, '(a)') 'usage: energy MESH'
    stop 2
  end if

  ! Read the mesh and copy it into our own arrays, as a solver holding its mesh would.
  call check(erythro_mesh_read(trim(arg)//c_null_char, mesh), 'erythro_mesh_read')
  n = erythro_mesh_n_vertices(mesh)
  f = erythro_mesh_n_faces(mesh)
  allocate (x(3, n), forces(3, n), faces(3, f))
  call check(erythro_mesh_vertices(mesh, x, n), 'erythro_mesh_vertices')
  call check(erythro_mesh_faces(mesh, faces, f), 'erythro_mesh_faces')
  call erythro_mesh_free(mesh)

  ! The paper's Table 1 moduli, the mesh as its own reference state.
  call check(erythro_model_new(x, n, faces, f, c_null_ptr, c_null_ptr, model), 'erythro_model_new')
  n_terms = erythro_model_n_terms(model)
  allocate (energies(n_terms))
  call check(erythro_model_energy_and_forces(model, x, n, forces, energies, n_terms, total), &
             'erythro_model_energy_and_forces')

  write (*, '(a, 1x, i0)') 'n_vertices', n
  write (*, '(a, 1x, i0)') 'n_terms', n_terms
  do i = 1, n_terms
    write (*, '(a, 1x, a, 1x, es25.16e3)') 'energy', &
      c_string(erythro_model_term_name(model, i - 1)), energies(i)
  end do
  write (*, '(a, 1x, es25.16e3)') 'total', total
  do i = 1, n
    write (*, '(a, 1x, i0, 3(1x, es25.16e3))') 'force', i - 1, forces(:, i)
  end do

  ! Relax in place until the largest force is 1e-3 of its start (not compared).
  call check(erythro_relax(model, x, n, 'lbfgs'//c_null_char, 1d-3, 10000_c_int64_t, info), &
             'erythro_relax')
  write (*, '(a, i0, a, i0, a, es13.6, a, es10.3, a)') '# relaxed: ', info%steps, ' steps, stop ', &
    info%stop, ', E ', info%energy, ' J, max |F| ', info%max_force, ' N'

  ! A wrong length is an error code with a message, not a crash.
  status = erythro_model_energy(model, x, n - 1, c_null_ptr, 0_c_size_t, c_loc(total))
  write (*, '(a, i0, a, a)') '# wrong length: code ', status, ', ', c_string(erythro_last_error())

  call erythro_model_free(model)

contains

  !> Stops with the last error when a call failed.
  subroutine check(code, what)
    integer(c_int), intent(in) :: code
    character(len=*), intent(in) :: what
    if (code /= ERYTHRO_OK) then
      write (*, '(a, a, i0, a, a)') what, ' failed (code ', code, '): ', &
        c_string(erythro_last_error())
      error stop 1
    end if
  end subroutine check

end program energy
