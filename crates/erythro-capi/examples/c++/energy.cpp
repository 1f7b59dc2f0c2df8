// Energies and forces of a mesh under the paper's model, through erythro's C interface.
//
//   energy MESH.ply    prints "n_vertices N", "n_terms K", "energy NAME E" per term,
//                      "total E", then "force I FX FY FZ" per vertex (SI, %.17g),
//                      then a short relaxation as lines starting with '#'.
//
// Built and compared with the Rust numbers by crates/erythro-capi/examples/check.sh.

#include "erythro.h"

#include <cstdio>
#include <cstdlib>
#include <vector>

// Prints the last error of a failed call and exits.
static void check(int code, const char* what) {
    if (code != ERYTHRO_OK) {
        std::fprintf(stderr, "%s failed (code %d): %s\n", what, code, erythro_last_error());
        std::exit(1);
    }
}

int main(int argc, char** argv) {
    if (argc != 2) {
        std::fprintf(stderr, "usage: %s MESH\n", argv[0]);
        return 2;
    }

    // Read the mesh and copy it into our own arrays, as a solver holding its mesh would.
    erythro_mesh* mesh = nullptr;
    check(erythro_mesh_read(argv[1], &mesh), "erythro_mesh_read");
    const size_t n = erythro_mesh_n_vertices(mesh);
    const size_t f = erythro_mesh_n_faces(mesh);
    std::vector<double> x(3 * n);
    std::vector<uint32_t> faces(3 * f);
    check(erythro_mesh_vertices(mesh, x.data(), n), "erythro_mesh_vertices");
    check(erythro_mesh_faces(mesh, faces.data(), f), "erythro_mesh_faces");
    erythro_mesh_free(mesh);

    // The paper's Table 1 moduli (NULL), the mesh as its own reference state (NULL).
    erythro_model* model = nullptr;
    check(erythro_model_new(x.data(), n, faces.data(), f, nullptr, nullptr, &model),
          "erythro_model_new");
    const size_t n_terms = erythro_model_n_terms(model);
    std::vector<double> energies(n_terms);
    std::vector<double> forces(3 * n);
    double total = 0.0;
    check(erythro_model_energy_and_forces(model, x.data(), n, forces.data(), energies.data(),
                                          n_terms, &total),
          "erythro_model_energy_and_forces");

    std::printf("n_vertices %zu\nn_terms %zu\n", n, n_terms);
    for (size_t i = 0; i < n_terms; ++i) {
        std::printf("energy %s %.17g\n", erythro_model_term_name(model, i), energies[i]);
    }
    std::printf("total %.17g\n", total);
    for (size_t i = 0; i < n; ++i) {
        std::printf("force %zu %.17g %.17g %.17g\n", i, forces[3 * i], forces[3 * i + 1],
                    forces[3 * i + 2]);
    }

    // Relax in place until the largest force is 1e-3 of its start (not compared).
    erythro_relax_info info;
    check(erythro_relax(model, x.data(), n, "lbfgs", 1e-3, 10000, &info), "erythro_relax");
    std::printf("# relaxed: %llu steps, stop %d, E %.6e J, max |F| %.3e N (from %.3e N)\n",
                static_cast<unsigned long long>(info.steps), info.stop, info.energy,
                info.max_force, info.initial_max_force);

    // A wrong length is an error code with a message, not a crash.
    int code = erythro_model_energy(model, x.data(), n - 1, nullptr, 0, &total);
    std::printf("# wrong length: code %d, %s\n", code, erythro_last_error());

    erythro_model_free(model);
    return 0;
}
