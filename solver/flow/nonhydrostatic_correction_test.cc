// The correction step's algebra (flow/nonhydrostatic_correction.h) on a
// small triangulation with random intermediate velocities: the pressure
// matrix is symmetric positive definite, the projected velocities satisfy
// every constraint, a second projection changes nothing, the hull's columns
// keep their net inflow, and the kept factorization's conjugate gradients
// converge.
#include "solver/flow/nonhydrostatic_correction.h"

#include <gtest/gtest.h>

#include <Eigen/SparseCholesky>
#include <random>

#include "solver/mesh/rectangle_mesh.h"

namespace rowflow {
namespace {

struct Fixture {
  Mesh mesh;
  FlowOptions options;
  Eigen::VectorXd area;
  Eigen::MatrixXd dz_edge, dz_cell;
  std::vector<char> contact;
  std::vector<int> hull_cells;  // the contact cells and a free rim around them
  NonHydrostaticCorrection::Input in;

  explicit Fixture(int layers, bool open = false, unsigned seed = 7) {
    RectangleMeshOptions m;
    if (open) m.west = m.east = m.south = m.north = BoundaryKind::kOpen;
    m.x_min_m = 0.0;
    m.x_max_m = 3.0;
    m.y_min_m = 0.0;
    m.y_max_m = 2.0;
    m.spacing_m = 0.4;
    mesh = MakeRectangleMesh(m);
    options.num_layers = layers;
    options.depth_m = 2.0;
    options.pressure = "nonhydrostatic";
    options.nonhydrostatic_tolerance = 1e-13;
    area.resize(mesh.num_cells());
    for (int i = 0; i < mesh.num_cells(); ++i) area[i] = mesh.cell_area_m2(i);
    std::mt19937 gen(seed);
    std::uniform_real_distribution<double> wave(-0.1, 0.1);
    const double dz0 = options.depth_m / layers;
    dz_edge = Eigen::MatrixXd::Constant(layers, mesh.num_edges(), dz0);
    dz_cell = Eigen::MatrixXd::Constant(layers, mesh.num_cells(), dz0);
    // The top layer follows a wavy surface; a few cells pressed by a hull.
    for (int j = 0; j < mesh.num_edges(); ++j) dz_edge(layers - 1, j) += wave(gen);
    for (int i = 0; i < mesh.num_cells(); ++i) dz_cell(layers - 1, i) += wave(gen);
    contact.assign(mesh.num_cells(), 0);
    for (int i = 0; i < mesh.num_cells(); ++i) {
      const Eigen::Vector2d c = mesh.cell_centroid(i);
      contact[i] = std::abs(c.x() - 1.5) < 0.6 && std::abs(c.y() - 1.0) < 0.3;
      if (std::abs(c.x() - 1.5) < 0.9 && std::abs(c.y() - 1.0) < 0.5) hull_cells.push_back(i);
    }
    in.dt_s = 0.05;
    in.dz_edge_m = &dz_edge;
    in.dz_cell_m = &dz_cell;
    in.contact = &contact;
    in.hull_cells = &hull_cells;
    in.theta = 0.55;
  }

  void Random(Eigen::MatrixXd* u, Eigen::MatrixXd* wbar, unsigned seed) const {
    std::mt19937 gen(seed);
    std::normal_distribution<double> n01;
    *u = Eigen::MatrixXd::Zero(options.num_layers, mesh.num_edges());
    for (int j = 0; j < mesh.num_edges(); ++j)
      if (mesh.edge_boundary_kind(j) != BoundaryKind::kWall || !mesh.is_boundary_edge(j))
        for (int k = 0; k < options.num_layers; ++k) (*u)(k, j) = 0.1 * n01(gen);
    *wbar = Eigen::MatrixXd::Zero(options.num_layers, mesh.num_cells());
    for (int i = 0; i < mesh.num_cells(); ++i)
      for (int k = 0; k < options.num_layers; ++k) (*wbar)(k, i) = 0.05 * n01(gen);
  }

  Eigen::VectorXd WTop(const NonHydrostaticCorrection& c, const Eigen::MatrixXd& u) const {
    // The column's surface velocity with u: -sum_k D_k / A = w on interface N.
    return c.InterfaceVerticalVelocity(in, u).row(options.num_layers - 1).transpose();
  }
};

TEST(NonHydrostaticCorrection, PressureMatrixIsSymmetricPositiveDefinite) {
  for (int layers : {1, 2, 3}) {
    Fixture f(layers);
    NonHydrostaticCorrection c(f.mesh, f.options, f.area);
    Eigen::MatrixXd u, wbar, q;
    Eigen::VectorXd deta;
    f.Random(&u, &wbar, 1);
    NonHydrostaticSummary s;
    ASSERT_TRUE(c.Apply(f.in, &u, &wbar, &q, &deta, &s)) << s.message;
    const Eigen::SparseMatrix<double>& a = c.matrix();
    const Eigen::SparseMatrix<double> at = a.transpose();
    const double asym = (a - at).norm(), norm = a.norm();
    EXPECT_EQ(asym, 0.0) << "layers " << layers << ": |S - S^T| / |S| = " << asym / norm;
    Eigen::SimplicialLLT<Eigen::SparseMatrix<double>> llt(a);
    EXPECT_EQ(llt.info(), Eigen::Success) << "layers " << layers << ": S is not positive definite";
    EXPECT_GT(s.contact_cells, 0);
    EXPECT_GT(f.hull_cells.size(), static_cast<size_t>(s.contact_cells)) << "some hull cells are free";
  }
}

TEST(NonHydrostaticCorrection, ContactOutsideTheHullCellsIsRefused) {
  Fixture f(2);
  NonHydrostaticCorrection c(f.mesh, f.options, f.area);
  f.hull_cells.clear();
  Eigen::MatrixXd u, wbar, q;
  Eigen::VectorXd deta;
  f.Random(&u, &wbar, 6);
  NonHydrostaticSummary s;
  EXPECT_FALSE(c.Apply(f.in, &u, &wbar, &q, &deta, &s));
  EXPECT_NE(s.message.find("not among the hull's cells"), std::string::npos) << s.message;
}

TEST(NonHydrostaticCorrection, ProjectedVelocitiesSatisfyEveryConstraintAndAreAFixedPoint) {
  for (int config = 0; config < 4; ++config) {
    const int layers = config < 3 ? 1 << config : 2;  // 1, 2, 4 layers walled; 2 layers open
    const bool open = config == 3;
    SCOPED_TRACE(open ? "open boundaries" : "walls");
    Fixture f(layers, open);
    NonHydrostaticCorrection c(f.mesh, f.options, f.area);
    Eigen::MatrixXd u, wbar, q;
    Eigen::VectorXd deta;
    f.Random(&u, &wbar, 2);
    const Eigen::MatrixXd u0 = u;
    const Eigen::VectorXd w_top0 = f.WTop(c, u0);
    const double defect0 = c.ConstraintResidual(f.in, u0, wbar, w_top0).cwiseAbs().maxCoeff();
    NonHydrostaticSummary s;
    ASSERT_TRUE(c.Apply(f.in, &u, &wbar, &q, &deta, &s)) << s.message;
    // Every interface's constraint, with the hull's columns at their own
    // surface velocity: relative to the random start's defect.
    EXPECT_LT(s.max_continuity_defect_m_s * f.area.maxCoeff(), 1e-10 * defect0) << "layers " << layers;
    // The interface w from continuity has the projected layer means.
    const Eigen::MatrixXd w = c.InterfaceVerticalVelocity(f.in, u);
    double mean_err = 0.0;
    for (int i = 0; i < f.mesh.num_cells(); ++i)
      for (int k = 0; k < layers; ++k)
        mean_err = std::max(mean_err, std::abs(0.5 * ((k ? w(k - 1, i) : 0.0) + w(k, i)) - wbar(k, i)));
    EXPECT_LT(mean_err, 1e-10 * wbar.cwiseAbs().maxCoeff()) << "layers " << layers;
    // Under the hull the column's net inflow, hence eta, is unchanged; q_N
    // is zero on the free surface.
    double hull_change = 0.0, free_q = 0.0;
    for (int i = 0; i < f.mesh.num_cells(); ++i) {
      if (f.contact[i]) hull_change = std::max(hull_change, std::abs(deta[i]));
      else free_q = std::max(free_q, std::abs(q(layers, i)));
    }
    EXPECT_LT(hull_change, 1e-12 * deta.cwiseAbs().maxCoeff() + 1e-300) << "layers " << layers;
    EXPECT_EQ(free_q, 0.0);
    // Volume: what eta gains is what the corrected open boundaries did not
    // carry out.
    double gained = 0.0;
    for (int i = 0; i < f.mesh.num_cells(); ++i) gained += f.area[i] * deta[i];
    EXPECT_NEAR(gained, -s.boundary_outflow_m3, 1e-14 * (std::abs(s.boundary_outflow_m3) + 1e-3));
    if (open) {
      EXPECT_NE(s.boundary_outflow_m3, 0.0);
    }
    // Projecting again changes nothing.
    const Eigen::MatrixXd u1 = u, wbar1 = wbar;
    ASSERT_TRUE(c.Apply(f.in, &u, &wbar, &q, &deta, &s)) << s.message;
    EXPECT_LT((u - u1).cwiseAbs().maxCoeff(), 1e-10 * (u1 - u0).cwiseAbs().maxCoeff()) << "layers " << layers;
    EXPECT_LT((wbar - wbar1).cwiseAbs().maxCoeff(), 1e-10 * wbar1.cwiseAbs().maxCoeff());
  }
}

TEST(NonHydrostaticCorrection, KeptFactorizationPreconditionsLaterSolves) {
  Fixture f(2);
  f.options.nonhydrostatic_tolerance = 1e-12;
  f.options.nonhydrostatic_refactor_iterations = 1000;  // never refactorize here
  NonHydrostaticCorrection c(f.mesh, f.options, f.area);
  Eigen::MatrixXd u, wbar, q;
  Eigen::VectorXd deta;
  NonHydrostaticSummary s;
  f.Random(&u, &wbar, 3);
  ASSERT_TRUE(c.Apply(f.in, &u, &wbar, &q, &deta, &s)) << s.message;
  EXPECT_EQ(s.factorizations, 1);
  EXPECT_LE(s.cg_iterations, 2) << "the factor of the matrix itself";
  const int analyses = c.pattern_analyses();
  // The surface moves by 1 cm and the hull's contact set grows by a cell:
  // the old factor still preconditions the new matrix well.
  for (int j = 0; j < f.mesh.num_edges(); ++j) f.dz_edge(1, j) += 0.01 * std::sin(3.0 * j);
  for (int i = 0; i < f.mesh.num_cells(); ++i) f.dz_cell(1, i) += 0.01 * std::cos(2.0 * i);
  for (int i : f.hull_cells)
    if (!f.contact[i]) {
      f.contact[i] = 1;
      break;
    }
  f.Random(&u, &wbar, 4);
  ASSERT_TRUE(c.Apply(f.in, &u, &wbar, &q, &deta, &s)) << s.message;
  EXPECT_EQ(s.factorizations, 0);
  EXPECT_EQ(c.pattern_analyses(), analyses) << "the hull's cells did not change";
  EXPECT_LE(s.relative_residual, 1e-12);
  EXPECT_LE(s.cg_iterations, 20);
  std::printf("kept factor after a 1 cm surface change and one more hull cell: %d iterations, residual %.2e\n",
              s.cg_iterations, s.relative_residual);
}

TEST(NonHydrostaticCorrection, DryLayerUnderTheHullIsRefusedWithItsCell) {
  Fixture f(2);
  NonHydrostaticCorrection c(f.mesh, f.options, f.area);
  f.dz_cell(1, 5) = 0.0;
  Eigen::MatrixXd u, wbar, q;
  Eigen::VectorXd deta;
  f.Random(&u, &wbar, 5);
  NonHydrostaticSummary s;
  EXPECT_FALSE(c.Apply(f.in, &u, &wbar, &q, &deta, &s));
  EXPECT_NE(s.message.find("layer 1 of cell 5"), std::string::npos) << s.message;
  EXPECT_NE(s.message.find("flow.num_layers = 2"), std::string::npos) << s.message;
}

}  // namespace
}  // namespace rowflow
