#pragma once
// Drill-string geometry and its finite-element discretisation (torsional and axial bars).
// Nodes run from the top (node 0, at the top drive) to the bit (last node). Coordinates:
// torsion positive in the drilling direction, axial positive downhole. SI units throughout.
// Bar elements: k = GJ/L (torsion), EA/L (axial); lumped mass ρJL/2, ρAL/2 per end, or the
// consistent mass ρJL/6·[2 1; 1 2] (e.g. Cook et al., Concepts and Applications of FEA, §2.3).
#include "drillsim/drillstring/error.hpp"

#include <Eigen/Dense>
#include <Eigen/Sparse>

#include <cmath>

#include <string>
#include <vector>

namespace drillsim::ds {

struct Section {
  std::string name;             ///< e.g. "drill pipe", "HWDP", "collars"
  double length_m = 0.0;
  double od_m = 0.0;            ///< outer diameter
  double id_m = 0.0;            ///< inner diameter
  double youngs_modulus_Pa = 210e9;
  double shear_modulus_Pa = 80.8e9;
  double density_kg_m3 = 7850.0;
  double max_element_m = 10.0;  ///< largest element length in this section
  double yield_strength_Pa = 517e6;  ///< minimum yield strength (API 5DP grade E-75)

  /// The case-facing table (docs/DESIGN.md §7); validate() checks its ranges.
  static const params::Descriptor<Section>& descriptor();
  double polar_moment_m4() const;  ///< J = π(OD⁴ − ID⁴)/32
  double area_m2() const;          ///< A = π(OD² − ID²)/4
  /// Torque at which the outer fibre yields in pure torsion: τ_y J / (OD/2) with the von Mises
  /// shear yield τ_y = σ_y/√3 (API RP 7G: Q = 0.096167 J Y_m / D in in-lb units, the same).
  double torsional_yield_torque_N_m() const;
  double torsional_wave_speed_m_s() const { return std::sqrt(shear_modulus_Pa / density_kg_m3); }
  double axial_wave_speed_m_s() const { return std::sqrt(youngs_modulus_Pa / density_kg_m3); }
};

enum class TopMode { PI, Prescribed };
enum class AxialMode { ConstantWob, HookLoad, TopVelocity };
enum class MassModel { Lumped, Consistent };

struct TopDrive {
  TopMode mode = TopMode::PI;
  double rpm = 120.0;            ///< reference (set-point) speed [rev/min]
  double inertia_kg_m2 = 500.0;  ///< top-drive rotor inertia (PI mode)
  double kp_N_m_s = 1000.0;      ///< proportional gain [N·m/(rad/s)]
  double ki_N_m = 5000.0;        ///< integral gain [N·m/rad]
  /// The case-facing table (docs/DESIGN.md §7); validate() checks its ranges.
  static const params::Descriptor<TopDrive>& descriptor();
  double omega_rad_s() const;
};

struct Axial {
  AxialMode mode = AxialMode::ConstantWob;
  double wob_N = 100e3;            ///< ConstantWob / HookLoad: weight on bit in steady drilling
  double top_velocity_m_s = 0.0;   ///< TopVelocity: prescribed top (block) speed
  double top_mass_kg = 10e3;       ///< HookLoad: travelling block + top drive mass
  double gravity_m_s2 = 9.81;
  double mud_density_kg_m3 = 1200.0;  ///< buoyancy of the string (vertical well)
  /// The case-facing table (docs/DESIGN.md §7); validate() checks its ranges.
  static const params::Descriptor<Axial>& descriptor();
};

struct Bit {
  double radius_m = 0.108;      ///< 8½-in bit
  double inertia_kg_m2 = 2.0;   ///< added at the bit node
  double mass_kg = 100.0;
  int blades = 5;
  /// The case-facing table (docs/DESIGN.md §7); validate() checks its ranges.
  static const params::Descriptor<Bit>& descriptor();
};

struct Damping {
  /// Modal damping ratios per elastic mode (the last value applies to all higher modes).
  std::vector<double> torsional_ratios{0.01};
  std::vector<double> axial_ratios{0.02};
  double torsional_viscous_N_m_s = 0.0;  ///< distributed, per metre and per rad/s [N·m·s/m]
  double axial_viscous_N_s_m2 = 0.0;     ///< distributed, per metre and per m/s [N·s/m²]
  /// The case-facing table (docs/DESIGN.md §7); validate() checks its ranges.
  static const params::Descriptor<Damping>& descriptor();
};

struct StringParams {
  std::vector<Section> sections;  ///< top to bottom
  MassModel mass = MassModel::Lumped;
  TopDrive top;
  Axial axial;
  Bit bit;
  Damping damping;
  /// The case-facing table of the string's own fields (the element mass), docs/DESIGN.md §7.
  static const params::Descriptor<StringParams>& descriptor();
};

/// Elements of a section: ⌈length / max_element⌉ (at least 1), as a double so that a count
/// beyond the integer range is reported instead of overflowing.
double element_count(const Section& s);
/// Most nodes a model may have: its state (2 torsional + 2 axial entries per node) is indexed
/// by int.
inline constexpr double kMaxNodes = 2.0e8;

/// Validate geometry and physical ranges (and the node count against kMaxNodes); throws
/// std::invalid_argument naming the item (ParameterError for a field outside its described
/// range).
void validate(const StringParams& p);

/// One bar (torsional or axial) discretised: full node set 0..N (N = bit).
struct BarModel {
  Eigen::VectorXd z_m;      ///< node depth below the top [m]
  /// Stiffness and mass (n×n, tridiagonal; mass diagonal when lumped), stored sparse so that
  /// a 10 000-node string costs O(n) memory (docs/STRING_NUMERICS.md, large strings).
  Eigen::SparseMatrix<double> K;
  Eigen::SparseMatrix<double> M;  ///< incl. lumped ends
  Eigen::VectorXd node_length_m;  ///< length of string attributed to each node (for distributed loads)
  Eigen::VectorXd weight_N;       ///< axial: buoyed gravity load per node (lumped)
};

struct StringFE {
  BarModel torsion;  ///< incl. top-drive inertia at node 0 (PI mode), bit inertia at node N
  BarModel axial;    ///< incl. top mass at node 0 (HookLoad mode), bit mass at node N
  std::vector<int> section_of_element;
  int nodes() const { return static_cast<int>(torsion.z_m.size()); }
  double total_length_m() const { return torsion.z_m[torsion.z_m.size() - 1]; }
};

StringFE discretise(const StringParams& p);

/// Free DOFs of a bar: all nodes, or all but node 0 when the top is prescribed.
struct Partition {
  int first = 0;  ///< first free node (0 or 1)
  int n = 0;      ///< number of free DOFs
};

/// Modal damping matrix C = M Φ diag(2ζ_k ω_k) Φᵀ M over the elastic (ω > 0) modes of (K, M),
/// so that Φᵀ C Φ = diag(2ζ_k ω_k) (Φ mass-normalised). Rigid modes get no damping.
Eigen::MatrixXd modal_damping_matrix(const Eigen::MatrixXd& K, const Eigen::MatrixXd& M,
                                     const std::vector<double>& ratios);
/// Ratio of the elastic mode number `elastic` (0-based) from a ratio list (last one repeats).
double modal_ratio(const std::vector<double>& ratios, int elastic);

struct Modes {
  Eigen::VectorXd omega_rad_s;  ///< natural angular frequencies, ascending (rigid modes ≈ 0)
  Eigen::MatrixXd shapes;       ///< mass-normalised mode shapes (columns) on the free DOFs
  Eigen::VectorXd bit_amplitude;  ///< φ_k at the bit node (mass-normalised) [1/√(kg·m²)] or [1/√kg]
  Eigen::VectorXd frequency_Hz() const { return omega_rad_s / (2.0 * M_PI); }
};

/// Generalised symmetric eigenproblem K φ = ω² M φ on the free DOFs [first, N] (dense: every
/// mode; the reference for the sparse solver below).
Modes modal_analysis(const Eigen::MatrixXd& K, const Eigen::MatrixXd& M, int first);

/// The lowest `count` modes of K φ = ω² M φ on the free DOFs [first, N] by shift-invert Lanczos
/// (Spectra 1.0, SymGEigsShiftSolver) on the sparse matrices: O(n·count²) work, O(n·count)
/// memory. Shapes mass-normalised, positive at the bit, as modal_analysis(). Throws
/// std::runtime_error when the iteration does not converge.
Modes lowest_modes(const Eigen::SparseMatrix<double>& K, const Eigen::SparseMatrix<double>& M, int first,
                   int count);

/// Upper bound of the highest natural frequency √(λ_max(M⁻¹K)) by Gershgorin's theorem (tight
/// for a uniform chain; with consistent mass 3× looser in ω²) [rad/s].
double omega_max_bound_rad_s(const Eigen::SparseMatrix<double>& K, const Eigen::SparseMatrix<double>& M);

/// Free DOFs up to which string_modes() and the stability analysis take the dense solve (every
/// mode, exact reference); above it the sparse solver computes the lowest modes only.
inline constexpr int kDenseModesMaxDofs = 2000;

/// The lowest min(count, n) modes: dense (every mode computed) for n <= kDenseModesMaxDofs or
/// when count >= n − 1, else lowest_modes().
Modes string_modes(const Eigen::SparseMatrix<double>& K, const Eigen::SparseMatrix<double>& M, int first,
                   int count);

/// Modal damping without a dense matrix (large strings): C = β K + U diag(c) Uᵀ with U = M Φ_m
/// over the lowest m computed modes. The modes k <= m get exactly 2ζ_k ω_k (c_k = 2ζ_k ω_k −
/// β ω_k²); the higher modes get the stiffness-proportional residual β K, ζ_k = β ω_k / 2 with
/// β = 2 ζ_m / ω_m (matched at the highest computed mode, so ζ rises linearly above it).
/// With m = n the residual vanishes and C equals modal_damping_matrix() (docs/STRING_NUMERICS.md).
struct LowRankDamping {
  double beta = 0;                     ///< stiffness-proportional residual [s]
  Eigen::SparseMatrix<double> sparse;  ///< sparse part (β K; Rayleigh: α M + β K)
  Eigen::MatrixXd U;                   ///< M Φ_m (n×m)
  Eigen::VectorXd c;                   ///< per computed mode
  Eigen::VectorXd omega_rad_s;         ///< the computed modes' frequencies
  int size() const { return static_cast<int>(sparse.rows()); }
  int rank() const { return static_cast<int>(U.cols()); }
  void apply(const Eigen::VectorXd& x, Eigen::VectorXd& y) const;  ///< y = C x
  double row_dot(int i, const Eigen::VectorXd& x) const;           ///< (C x)_i
  double coeff(int i, int j) const;                                ///< C(i, j), O(m)
  Eigen::MatrixXd dense() const;  ///< C as a dense matrix (small strings, tests)
};
/// Modes: the lowest min(modes, n) (all when modes >= n − 1).
LowRankDamping low_rank_modal_damping(const Eigen::SparseMatrix<double>& K, const Eigen::SparseMatrix<double>& M,
                                      const std::vector<double>& ratios, int modes);

}  // namespace drillsim::ds
