// Scene file loading. The parameter table below is the one place a scene parameter is declared:
// it drives parsing, defaults, validation messages and the generated documentation.

#include "mpscave/sim/Scene.hpp"

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <limits>
#include <map>
#include <nlohmann/json.hpp>
#include <sstream>
#include <stdexcept>

#include "mpscave/sim/Errors.hpp"

namespace mpscave::sim {
namespace {

using nlohmann::json;
constexpr double kInf = std::numeric_limits<double>::infinity();

enum class Kind { Number, Integer, Word, WordList, Vector, Text, Object, Array };

struct Param {
  const char* key;
  Kind kind;
  const char* unit;
  const char* defaultText;  ///< JSON text of the default; nullptr = required
  const char* description;
  double min = -kInf;  ///< numbers: allowed range
  double max = kInf;
  bool minExclusive = false;
  std::vector<std::string> words = {};  ///< Word/WordList: allowed words
};

struct Section {
  const char* pointer;  ///< "" for the root, "/time", "/fluid/*" for array elements
  const char* description;
  std::vector<Param> params;
};

const std::vector<std::string> kSides = {"left", "right", "bottom", "top", "front", "back"};

const std::vector<Section>& schema() {
  static const std::vector<Section> table = {
      {"",
       "The scene file's top level.",
       {
           {"format",
            Kind::Word,
            "",
            "\"mpscave-scene\"",
            "File type marker.",
            -kInf,
            kInf,
            false,
            {"mpscave-scene"}},
           {"version", Kind::Integer, "", nullptr, "Scene format version; this build reads version 1.", 1, 1},
           {"description", Kind::Text, "", "\"\"", "What the scene shows, for people."},
           {"dimension", Kind::Integer, "", nullptr, "2 or 3.", 2, 3},
           {"l0", Kind::Number, "m", nullptr, "Initial particle spacing.", 0, kInf, true},
           {"rho0", Kind::Number, "kg/m^3", "1000", "Rest density.", 0, kInf, true},
           {"nu", Kind::Number, "m^2/s", "1e-6", "Kinematic viscosity.", 0, 1},
           {"gravity", Kind::Vector, "m/s^2", "null",
            "Gravity; default 9.81 down the last axis (y in 2D, z in 3D)."},
           {"time", Kind::Object, "", nullptr, "Section: time stepping (see /time)."},
           {"pressure", Kind::Object, "", "{}", "Section: pressure solve (see /pressure)."},
           {"kernel", Kind::Object, "", "{}", "Section: operator radii (see /kernel)."},
           {"surface", Kind::Object, "", "{}", "Section: free-surface detection (see /surface)."},
           {"collision", Kind::Object, "", "{}", "Section: collision model (see /collision)."},
           {"walls",
            Kind::Word,
            "",
            "\"particles\"",
            "How solids act on the water: particles (wall and dummy particles; their pressure per "
            "/pressure/walls) or distance (solids as signed distance fields: no solid particles, the wall's "
            "share of each operator from the distance and a volume map; docs/method-as-implemented.md, "
            "Walls).",
            -kInf,
            kInf,
            false,
            {"particles", "distance"}},
           {"wall_slip",
            Kind::Word,
            "",
            "\"no-slip\"",
            "Distance walls' viscous condition: no-slip (zero velocity at the wall) or free-slip (zero "
            "normal "
            "velocity).",
            -kInf,
            kInf,
            false,
            {"no-slip", "free-slip"}},
           {"tank", Kind::Object, "", "null", "Section: the tank (see /tank)."},
           {"fluid", Kind::Array, "", "[]",
            "Array of fluid boxes (see /fluid/*); a scene needs fluid boxes, an inflow, or both."},
           {"obstacles", Kind::Array, "", "[]", "Array of solid boxes (see /obstacles/*)."},
           {"bodies", Kind::Array, "", "[]",
            "Array of moving solids with a prescribed motion (see /bodies/*); distance walls only."},
           {"inflow", Kind::Array, "", "[]", "Array of inflow boundaries (see /inflow/*)."},
           {"outflow", Kind::Array, "", "[]", "Array of outflow boxes (see /outflow/*)."},
           {"meshes", Kind::Array, "", "[]", "Array of solid meshes, 3D (see /meshes/*)."},
           {"domain", Kind::Object, "", "null", "Section: simulation domain (see /domain)."},
           {"water_surface", Kind::Object, "", "{}",
            "Section: how the water surface is built from the particles for display (see /water_surface)."},
           {"viewer", Kind::Object, "", "{}",
            "Section: where the viewer (the CAVE's floor centre, the HMD's stage) starts (see /viewer)."},
       }},
      {"/time",
       "Time stepping.",
       {
           {"end", Kind::Number, "s", nullptr, "Simulated time at which the run ends.", 0, kInf, true},
           {"output_interval", Kind::Number, "s", "0.02", "Simulated time between outputs.", 0, kInf, true},
           {"step",
            Kind::Word,
            "",
            "\"adaptive\"",
            "fixed: dt as given; adaptive: Courant and viscous limits.",
            -kInf,
            kInf,
            false,
            {"adaptive", "fixed"}},
           {"dt", Kind::Number, "s", "0.001", "Step for step = fixed.", 0, kInf, true},
           {"courant", Kind::Number, "", "0.2", "Adaptive: dt <= courant l0 / max speed.", 0, 1, true},
           {"max_dt", Kind::Number, "s", "0.001", "Adaptive: largest step.", 0, kInf, true},
           {"viscous_number", Kind::Number, "", "0.2", "Adaptive: dt <= viscous_number l0^2 / nu.", 0, 1,
            true},
       }},
      {"/pressure",
       "Pressure Poisson equation and its solve (docs/method.md section 2).",
       {
           {"source",
            Kind::Word,
            "",
            "\"derived\"",
            "Source term: derived (eq. 37), density (eq. 34, standard MPS), divergence (rho0/dt div V*), "
            "mixed (Tanaka-Masunaga).",
            -kInf,
            kInf,
            false,
            {"derived", "density", "divergence", "mixed"}},
           {"density",
            Kind::Word,
            "",
            "\"number-density\"",
            "Intermediate density Rho*: number-density (rho0 n*/n0) or deformation (eq. 22).",
            -kInf,
            kInf,
            false,
            {"number-density", "deformation"}},
           {"solver", Kind::Word, "", "\"deflated-cg\"",
            "deflated-cg (conjugate gradient, symmetric Gauss-Seidel, deflated by particle aggregates), iccg "
            "(conjugate gradient, incomplete Cholesky) or cholmod (direct).",
            -kInf, kInf, false, solverWords()},
           {"tolerance", Kind::Number, "", "1e-6", "Relative residual |b - Ax| / |b| the solve must reach.",
            0, 0.5, true},
           {"max_iterations", Kind::Integer, "", "2000", "Iterations before the solve counts as failed.", 1,
            1e7},
           {"relaxation", Kind::Number, "", "0.3",
            "Derived and density sources: weight of the density deviation (1 = eq. 37 / 34 as written, which "
            "overshoots and blows up in still water; see README).",
            0, 1, true},
           {"gamma", Kind::Number, "", "0.01", "Mixed source: weight of the density term.", 0, 1},
           {"compressibility", Kind::Number, "1/Pa", "0", "alpha on the matrix diagonal (Ikeda et al. 2001).",
            0, 1e-3},
           {"gradient",
            Kind::Word,
            "",
            "\"corrected\"",
            "Pressure gradient: minimum-pressure form, corrected (with the corrective matrix, "
            "Khayyer & Gotoh 2011) or standard (Koshizuka & Oka 1996).",
            -kInf,
            kInf,
            false,
            {"corrected", "standard"}},
           {"negative",
            Kind::Word,
            "",
            "\"clamp\"",
            "Negative pressures after the solve: clamp to 0 or keep.",
            -kInf,
            kInf,
            false,
            {"clamp", "keep"}},
           {"walls",
            Kind::Word,
            "",
            "\"solved\"",
            "Wall particles' pressure: solved (unknowns of the system, like the fluid's) or mirrored (a "
            "fluid "
            "particle gives its wall and dummy neighbours its own pressure plus the hydrostatic difference "
            "rho0 g.r, zero where that is negative: a Neumann wall; solids leave the system; "
            "docs/method-as-implemented.md, Walls).",
            -kInf,
            kInf,
            false,
            {"solved", "mirrored"}},
       }},
      {"/kernel",
       "Influence radii of the MPS operators, in units of l0.",
       {
           {"re_gradient", Kind::Number, "l0", "2.1", "Number density, gradient and divergence.", 1, 5},
           {"re_laplacian", Kind::Number, "l0", "3.1", "Laplacian (viscosity and pressure).", 1, 5},
       }},
      {"/surface",
       "Free-surface detection: a candidate has n* < beta n0 and (fluid) a neighbour-centroid offset above "
       "the threshold; it is surface if n* < seed_beta n0 or if a chain of candidates joins it to such a "
       "one (a gap inside the water, whose candidates are joined to none, is not a free surface).",
       {
           {"beta", Kind::Number, "", "0.97", "Number-density threshold.", 0.5, 1},
           {"seed_beta", Kind::Number, "", "0.9",
            "Number-density threshold of a candidate that is surface by itself (at most beta; beta: every "
            "candidate is).",
            0.5, 1},
           {"centroid_offset", Kind::Number, "l0", "0.2", "Neighbour-centroid offset threshold.", 0, 2},
       }},
      {"/viewer",
       "The viewer's start for CAVE and HMD views (vr layer; the simulation ignores it): tracker space's "
       "origin, the floor under the CAVE's centre, is placed at `position`, its front wall facing `look_at` "
       "(only the horizontal direction counts). Always 3 numbers, also in 2D scenes (the slab's thickness "
       "is along z). null = chosen from the scene's bounds.",
       {
           {"position", Kind::Vector, "m", "null", "Where the viewer stands (tracker origin).", -kInf, kInf},
           {"look_at", Kind::Vector, "m", "null", "A point the viewer faces.", -kInf, kInf},
       }},
      {"/water_surface",
       "Surface reconstruction for display and mesh output (render layer; the simulation ignores it). "
       "Lengths "
       "in units of `lengths`; null = the method's measured default (docs/water-surface.md).",
       {
           {"method",
            Kind::Word,
            "",
            "\"smooth\"",
            "spheres (union of particle spheres) or smooth (Zhu & Bridson 2005).",
            -kInf,
            kInf,
            false,
            {"smooth", "spheres"}},
           {"rasteriser",
            Kind::Word,
            "",
            "\"blocks\"",
            "blocks (the project's own, default) or openvdb (ParticlesToLevelSet / rasterizeSmoothSpheres, "
            "3D).",
            -kInf,
            kInf,
            false,
            {"blocks", "openvdb"}},
           {"lengths",
            Kind::Word,
            "",
            "\"l0\"",
            "Unit of the lengths below: l0 or m.",
            -kInf,
            kInf,
            false,
            {"l0", "m"}},
           {"voxel_size", Kind::Number, "l0 or m", "null", "Voxel edge (smooth: 1 l0, spheres: 0.5 l0).", 0,
            kInf, true},
           {"particle_radius", Kind::Number, "l0 or m", "null",
            "Particle radius (smooth: 0.6 l0, spheres: 0.9 l0).", 0, kInf, true},
           {"search_radius", Kind::Number, "l0 or m", "null", "Smooth: kernel reach (2 l0).", 0, kInf, true},
           {"smoothing_passes", Kind::Integer, "", "1", "Laplacian level-set filter passes.", 0, 50},
           {"adaptivity", Kind::Number, "", "0", "Mesh adaptivity, 0 (uniform triangles) to 1.", 0, 1},
           {"slab_thickness", Kind::Number, "m", "0.1",
            "2D scenes: thickness of the slab the water is shown as.", 0, kInf, true},
       }},
      {"/collision",
       "Collision model: approaching velocity removed below a distance, also for pairs that came that close "
       "during the step and were past each other by its end.",
       {
           {"distance", Kind::Number, "l0", "0.5", "Collision distance.", 0, 1},
           {"restitution", Kind::Number, "", "0.2", "Coefficient of restitution.", 0, 1},
           {"passes", Kind::Integer, "", "2",
            "Collision passes per step: a pass after the first looks again at the pairs whose particles the "
            "previous pass changed (its pushes can drive a particle into a third one).",
            1, 8},
       }},
      {"/tank",
       "A box tank; walls of wall particles (pressure solved) backed by dummy particles.",
       {
           {"min", Kind::Vector, "m", nullptr, "Inner lower corner."},
           {"max", Kind::Vector, "m", nullptr, "Inner upper corner."},
           {"open", Kind::WordList, "", "[\"top\"]", "Sides without a wall.", -kInf, kInf, false, kSides},
           {"wall_layers", Kind::Integer, "", "2", "Layers of wall particles.", 1, 4},
           {"dummy_layers", Kind::Integer, "", "2", "Layers of dummy particles behind them.", 0, 6},
       }},
      {"/fluid/*",
       "A box of water particles on the l0 lattice.",
       {
           {"min", Kind::Vector, "m", nullptr, "Lower corner."},
           {"max", Kind::Vector, "m", nullptr, "Upper corner."},
           {"velocity", Kind::Vector, "m/s", "null", "Initial velocity (default 0)."},
       }},
      {"/obstacles/*",
       "A solid box: wall particles at its surface, dummy particles inside.",
       {
           {"min", Kind::Vector, "m", nullptr, "Lower corner."},
           {"max", Kind::Vector, "m", nullptr, "Upper corner."},
       }},
      {"/bodies/*",
       "A kinematic solid: a box, sphere or capsule about its centre, moved along a prescribed path (its "
       "centre's keyframes, or a start and a constant velocity). The water feels it through the distance "
       "walls' terms at its velocity (it pushes the water; no-slip drags it), and the force the water puts "
       "on it is reported. Needs \"walls\": \"distance\"; no part of it may be thinner than their reach.",
       {
           {"name", Kind::Text, "", "\"\"", "Name (default: body N)."},
           {"shape",
            Kind::Word,
            "",
            nullptr,
            "box, sphere or capsule.",
            -kInf,
            kInf,
            false,
            {"box", "sphere", "capsule"}},
           {"size", Kind::Vector, "m", "null", "Box: its full edge lengths."},
           {"radius", Kind::Number, "m", "null", "Sphere and capsule: the radius.", 0, kInf, true},
           {"length", Kind::Number, "m", "null",
            "Capsule: the distance between its end caps' centres, along the up axis (y in 2D, z in 3D).", 0,
            kInf},
           {"position", Kind::Vector, "m", "null", "The centre at t = 0 (with velocity; or give a path)."},
           {"velocity", Kind::Vector, "m/s", "null", "Constant velocity from position (default 0)."},
           {"path", Kind::Array, "", "null",
            "The centre's keyframes (see /bodies/*/path/*), linear between, held before the first and after "
            "the last; instead of position and velocity."},
           {"density", Kind::Number, "kg/m^3", "null",
            "Floating: the body is moved by the water's force and gravity from position at velocity "
            "(translation only: it does not turn); null for a kinematic body.",
            0, kInf, true},
       }},
      {"/bodies/*/path/*",
       "A keyframe of a body's centre.",
       {
           {"t", Kind::Number, "s", nullptr, "Time; strictly increasing along the path.", 0, kInf},
           {"position", Kind::Vector, "m", nullptr, "The centre at that time."},
       }},
      {"/inflow/*",
       "Water entering through a face: the upstream face of the zone (the one the velocity points away "
       "from) emits a layer of particles on the l0 lattice each time the last layer has moved l0, and "
       "particles inside the zone move at the given velocity. Flow rate = face area x speed; the water of "
       "the reservoir behind it is not simulated.",
       {
           {"min", Kind::Vector, "m", nullptr, "Lower corner of the zone."},
           {"max", Kind::Vector, "m", nullptr, "Upper corner of the zone."},
           {"velocity", Kind::Vector, "m/s", nullptr, "Velocity of the entering water, along one axis."},
           {"start", Kind::Number, "s", "0", "When the inflow starts.", 0, kInf},
           {"end", Kind::Number, "s", "null", "When it stops (null: never).", 0, kInf, true},
       }},
      {"/outflow/*",
       "Water leaving: fluid particles whose centre enters this box are removed.",
       {
           {"min", Kind::Vector, "m", nullptr, "Lower corner."},
           {"max", Kind::Vector, "m", nullptr, "Upper corner."},
       }},
      {"/meshes/*",
       "A solid from a mesh file (OBJ, glTF, PLY, STL), 3D only: drawn, and turned into wall particles "
       "within l0/4 of its surface and inside it, dummy particles deeper (from its signed distance, an "
       "OpenVDB level set sampled on the particle lattice); with distance walls, that distance is the wall. "
       "Closed meshes only (every edge shared by two triangles; a hole is refused, naming where), and with "
       "distance walls no part thinner than their reach ((the largest radius - 1) l0).",
       {
           {"file", Kind::Text, "", nullptr, "Mesh file, relative to the scene file's folder."},
           {"name", Kind::Text, "", "\"\"", "Name (default: the file's stem)."},
           {"scale", Kind::Number, "", "1", "File units to metres.", 0, kInf, true},
           {"up",
            Kind::Word,
            "",
            "\"z\"",
            "The file's up axis; the scene's is z.",
            -kInf,
            kInf,
            false,
            {"y", "z"}},
           {"translate", Kind::Vector, "m", "null", "Offset after scaling (default 0)."},
           {"colour", Kind::Vector, "", "null", "Linear albedo for display, 0..1 (default 0.7 grey)."},
           {"wall_layers", Kind::Integer, "", "2", "Layers of wall particles.", 1, 4},
           {"dummy_layers", Kind::Integer, "", "1", "Layers of dummy particles behind them.", 0, 6},
       }},
      {"/domain",
       "Particles leaving this box stop the run. Default: the tank and obstacles with their walls, plus the "
       "tank's height again above an open top. Required with meshes or without fluid boxes.",
       {
           {"min", Kind::Vector, "m", nullptr, "Lower corner."},
           {"max", Kind::Vector, "m", nullptr, "Upper corner."},
       }},
  };
  return table;
}

const char* kindName(Kind k) {
  switch (k) {
    case Kind::Number:
      return "number";
    case Kind::Integer:
      return "integer";
    case Kind::Word:
      return "word";
    case Kind::WordList:
      return "list of words";
    case Kind::Vector:
      return "vector";
    case Kind::Text:
      return "text";
    case Kind::Object:
      return "object";
    case Kind::Array:
      return "array";
  }
  return "?";
}

std::string joinWords(const std::vector<std::string>& words) {
  std::string s;
  for (std::size_t i = 0; i < words.size(); ++i) s += (i ? ", \"" : "\"") + words[i] + "\"";
  return s;
}

std::string typeName(const json& v) {
  return v.type_name();
}

/// Reads one JSON object against its section of the table.
class SectionReader {
 public:
  SectionReader(const json& object, std::string pointer, const Section& section, const std::string& file,
                int dim)
      : object_(object), pointer_(std::move(pointer)), section_(section), file_(file), dim_(dim) {
    if (!object_.is_object())
      throw InputError(file_, pointerOr("/"), "expected an object, got " + typeName(object_));
    for (const auto& item : object_.items()) {
      const bool known = std::any_of(section_.params.begin(), section_.params.end(),
                                     [&](const Param& p) { return item.key() == p.key; });
      if (!known) {
        std::string keys;
        for (const auto& p : section_.params) keys += std::string(keys.empty() ? "" : ", ") + p.key;
        throw InputError(file_, pointer_ + "/" + item.key(), "unknown key; expected one of: " + keys);
      }
    }
  }

  bool has(const char* key) const { return object_.contains(key) && !object_[key].is_null(); }
  const json& raw(const char* key) const { return object_.at(key); }
  std::string at(const char* key) const { return pointer_ + "/" + key; }

  double number(const char* key) const {
    const Param& p = param(key);
    const json v = value(p);
    if (!v.is_number()) fail(p, "expected a number" + unitSuffix(p) + ", got " + typeName(v));
    const double x = v.get<double>();
    checkRange(p, x, at(key));
    return x;
  }

  /// A number whose default is null: nullopt when absent.
  std::optional<double> optionalNumber(const char* key) const {
    if (value(param(key)).is_null()) return std::nullopt;
    return number(key);
  }

  int integer(const char* key) const {
    const Param& p = param(key);
    const json v = value(p);
    if (!v.is_number_integer()) fail(p, "expected an integer, got " + typeName(v));
    const double x = v.get<double>();
    checkRange(p, x, at(key));
    return v.get<int>();
  }

  std::string word(const char* key) const {
    const Param& p = param(key);
    return checkWord(p, value(p), at(key));
  }

  std::vector<std::string> words(const char* key) const {
    const Param& p = param(key);
    const json v = value(p);
    if (!v.is_array()) fail(p, "expected a list of words (" + joinWords(p.words) + "), got " + typeName(v));
    std::vector<std::string> out;
    for (std::size_t i = 0; i < v.size(); ++i)
      out.push_back(checkWord(p, v[i], at(key) + "/" + std::to_string(i)));
    return out;
  }

  std::string text(const char* key) const {
    const Param& p = param(key);
    const json v = value(p);
    if (!v.is_string()) fail(p, "expected a string, got " + typeName(v));
    return v.get<std::string>();
  }

  /// A vector of `dim` numbers; returns nullopt when absent and the default is null.
  std::optional<Eigen::Vector3d> vector(const char* key) const {
    const Param& p = param(key);
    const json v = value(p);
    if (v.is_null()) return std::nullopt;
    if (!v.is_array() || static_cast<int>(v.size()) != dim_)
      fail(p, "expected an array of " + std::to_string(dim_) + " numbers" + unitSuffix(p) + ", got " +
                  (v.is_array() ? std::to_string(v.size()) + " elements" : typeName(v)));
    Eigen::Vector3d out = Eigen::Vector3d::Zero();
    for (int i = 0; i < dim_; ++i) {
      if (!v[i].is_number() || !std::isfinite(v[i].get<double>()))
        throw InputError(file_, at(key) + "/" + std::to_string(i),
                         "expected a finite number, got " + typeName(v[i]));
      out[i] = v[i].get<double>();
    }
    return out;
  }

  Eigen::Vector3d requiredVector(const char* key) const { return *vector(key); }

 private:
  const Param& param(const char* key) const {
    for (const auto& p : section_.params)
      if (std::string(p.key) == key) return p;
    throw std::logic_error(std::string("SectionReader::param: '") + key + "' is not in the table");
  }
  json value(const Param& p) const {
    if (object_.contains(p.key)) return object_[p.key];
    if (!p.defaultText)
      throw InputError(file_, at(p.key),
                       std::string("missing required ") + kindName(p.kind) + ": " + p.description);
    return json::parse(p.defaultText);
  }
  [[noreturn]] void fail(const Param& p, const std::string& what) const {
    throw InputError(file_, at(p.key), what);
  }
  static std::string unitSuffix(const Param& p) {
    return *p.unit ? std::string(" in ") + p.unit : std::string();
  }
  void checkRange(const Param& p, double x, const std::string& where) const {
    const bool below = p.minExclusive ? !(x > p.min) : !(x >= p.min);
    if (!std::isfinite(x) || below || !(x <= p.max)) {
      std::ostringstream s;
      s << "value " << x << " out of range; expected " << (p.minExclusive ? "> " : ">= ") << p.min;
      if (p.max < kInf) s << " and <= " << p.max;
      s << unitSuffix(p);
      throw InputError(file_, where, s.str());
    }
  }
  std::string checkWord(const Param& p, const json& v, const std::string& where) const {
    if (!v.is_string())
      throw InputError(file_, where, "expected a word (" + joinWords(p.words) + "), got " + typeName(v));
    const auto s = v.get<std::string>();
    if (std::find(p.words.begin(), p.words.end(), s) == p.words.end())
      throw InputError(file_, where, "unknown word \"" + s + "\"; expected one of " + joinWords(p.words));
    return s;
  }
  std::string pointerOr(const std::string& fallback) const { return pointer_.empty() ? fallback : pointer_; }

  json object_;
  std::string pointer_;
  const Section& section_;
  const std::string& file_;
  int dim_;
};

const Section& section(const std::string& pointer) {
  for (const auto& s : schema())
    if (pointer == s.pointer) return s;
  throw std::logic_error("scene schema has no section " + pointer);
}

const json& emptyObject() {
  static const json e = json::object();
  return e;
}

Box readBox(const SectionReader& r, const std::string& file, int dim) {
  Box b{r.requiredVector("min"), r.requiredVector("max")};
  for (int a = 0; a < dim; ++a)
    if (!(b.max[a] > b.min[a]))
      throw InputError(file, r.at("max") + "/" + std::to_string(a), "expected max > min on every axis");
  return b;
}

bool overlaps(const Box& a, const Box& b, int dim) {
  for (int k = 0; k < dim; ++k)
    if (a.max[k] <= b.min[k] || b.max[k] <= a.min[k]) return false;
  return true;
}

bool contains(const Box& outer, const Box& inner, int dim, double eps) {
  for (int k = 0; k < dim; ++k)
    if (inner.min[k] < outer.min[k] - eps || inner.max[k] > outer.max[k] + eps) return false;
  return true;
}

Side sideFromWord(const std::string& w) {
  static const std::map<std::string, Side> m = {{"left", Side::Left},     {"right", Side::Right},
                                                {"bottom", Side::Bottom}, {"top", Side::Top},
                                                {"front", Side::Front},   {"back", Side::Back}};
  return m.at(w);
}

/// Solid layers (wall + dummy) a tank or mesh needs. Solved walls are unknowns and need their full number
/// density: layers reaching the Laplacian radius. Mirrored walls only complete the fluid's number density:
/// the first fluid layer, l0 in front of the first wall layer, reaches re_gradient - 1 l0 past it.
void checkSolidLayers(const Scene& s, int layers, const std::string& file, const std::string& pointer) {
  if (s.walls == WallModel::Distance) return;  // no solid particles
  const bool mirrored = s.wallPressure == WallPressure::Mirrored;
  const double needed = mirrored ? s.reGradient - 1.0 : s.reLaplacian;
  if (layers * 1.0 >= needed) return;
  std::ostringstream m;
  m << "wall_layers + dummy_layers must reach "
    << (mirrored ? "re_gradient - 1 l0 (" : "the Laplacian radius (") << needed << " l0) so that "
    << (mirrored ? "the fluid next to the walls sees" : "wall particles see") << " full number density";
  throw InputError(file, pointer, m.str());
}

}  // namespace

Scene parseScene(const std::string& jsonText, const std::string& file) {
  json root;
  try {
    root = json::parse(jsonText);
  } catch (const json::exception& e) {  // a syntax error, or a number out of double's range (1e999)
    throw InputError(file, "", std::string("not valid JSON: ") + e.what());
  }
  Scene s;
  s.file = file;
  if (!root.is_object()) throw InputError(file, "/", "expected a JSON object at the top level");
  // Dimension first: vectors are checked against it.
  {
    SectionReader probe(root, "", section(""), file, 3);
    s.dimension = probe.integer("dimension");
  }
  const int dim = s.dimension;
  const SectionReader top(root, "", section(""), file, dim);
  top.word("format");
  s.version = top.integer("version");
  s.description = top.text("description");
  s.l0 = top.number("l0");
  s.rho0 = top.number("rho0");
  s.walls = top.word("walls") == "distance" ? WallModel::Distance : WallModel::Particles;
  s.wallSlip = top.word("wall_slip") == "free-slip" ? WallSlip::FreeSlip : WallSlip::NoSlip;
  s.nu = top.number("nu");
  s.gravity = Eigen::Vector3d::Zero();
  s.gravity[dim - 1] = -9.81;
  if (auto g = top.vector("gravity")) s.gravity = *g;

  {
    if (!root.contains("time")) throw InputError(file, "/time", "missing required section: time stepping");
    const SectionReader r(root.at("time"), "/time", section("/time"), file, dim);
    s.endTime = r.number("end");
    s.outputInterval = r.number("output_interval");
    s.stepMode = r.word("step") == "fixed" ? TimeStepMode::Fixed : TimeStepMode::Adaptive;
    s.fixedDt = r.number("dt");
    s.courant = r.number("courant");
    s.maxDt = r.number("max_dt");
    s.viscousNumber = r.number("viscous_number");
  }
  {
    const SectionReader r(root.value("pressure", emptyObject()), "/pressure", section("/pressure"), file,
                          dim);
    const std::string src = r.word("source");
    s.source = src == "derived"   ? PressureSource::Derived
               : src == "density" ? PressureSource::Density
               : src == "mixed"   ? PressureSource::Mixed
                                  : PressureSource::Divergence;
    s.densityEstimate =
        r.word("density") == "deformation" ? DensityEstimate::Deformation : DensityEstimate::NumberDensity;
    s.solver = solverKindFromWord(r.word("solver"));
    s.tolerance = r.number("tolerance");
    s.maxIterations = r.integer("max_iterations");
    s.relaxation = r.number("relaxation");
    s.gamma = r.number("gamma");
    s.compressibility = r.number("compressibility");
    s.negativePressure = r.word("negative") == "keep" ? NegativePressure::Keep : NegativePressure::Clamp;
    s.gradient = r.word("gradient") == "standard" ? GradientScheme::Standard : GradientScheme::Corrected;
    s.wallPressure = r.word("walls") == "mirrored" ? WallPressure::Mirrored : WallPressure::Solved;
  }
  {
    const SectionReader r(root.value("kernel", emptyObject()), "/kernel", section("/kernel"), file, dim);
    s.reGradient = r.number("re_gradient");
    s.reLaplacian = r.number("re_laplacian");
  }
  {
    const SectionReader r(root.value("surface", emptyObject()), "/surface", section("/surface"), file, dim);
    s.surfaceBeta = r.number("beta");
    s.surfaceSeedBeta = r.number("seed_beta");
    if (s.surfaceSeedBeta > s.surfaceBeta) {
      std::ostringstream m;
      m << "value " << s.surfaceSeedBeta << " out of range; expected <= beta (" << s.surfaceBeta
        << "): a seed is a candidate";
      throw InputError(file, r.at("seed_beta"), m.str());
    }
    s.surfaceCentroidOffset = r.number("centroid_offset");
  }
  {
    const SectionReader r(root.value("collision", emptyObject()), "/collision", section("/collision"), file,
                          dim);
    s.collisionDistance = r.number("distance");
    s.restitution = r.number("restitution");
    s.collisionPasses = r.integer("passes");
  }
  {
    const SectionReader r(root.value("water_surface", emptyObject()), "/water_surface",
                          section("/water_surface"), file, dim);
    WaterSurface& w = s.waterSurface;
    w.method = r.word("method");
    w.rasteriser = r.word("rasteriser");
    w.lengthsInL0 = r.word("lengths") == "l0";
    w.voxelSize = r.optionalNumber("voxel_size");
    w.particleRadius = r.optionalNumber("particle_radius");
    w.searchRadius = r.optionalNumber("search_radius");
    w.smoothingPasses = r.integer("smoothing_passes");
    w.adaptivity = r.number("adaptivity");
    w.slabThickness = r.number("slab_thickness");
    if (w.rasteriser == "openvdb" && dim == 2)
      throw InputError(file, "/water_surface/rasteriser",
                       "the openvdb rasteriser reads 3D scenes; 2D uses blocks");
  }
  {
    // Viewer positions are 3D in every scene (a 2D slab is seen in 3D).
    const SectionReader r(root.value("viewer", emptyObject()), "/viewer", section("/viewer"), file, 3);
    s.viewer.position = r.vector("position");
    s.viewer.lookAt = r.vector("look_at");
    if (s.viewer.lookAt && !s.viewer.position)
      throw InputError(file, "/viewer/look_at", "give /viewer/position too");
  }
  if (top.has("tank")) {
    const SectionReader r(top.raw("tank"), "/tank", section("/tank"), file, dim);
    Tank t;
    t.inner = readBox(r, file, dim);
    for (const auto& w : r.words("open")) {
      const Side side = sideFromWord(w);
      if (dim == 2 && (side == Side::Front || side == Side::Back))
        throw InputError(file, "/tank/open",
                         "\"" + w + "\" is a 3D side; 2D tanks have left, right, bottom, top");
      t.open.push_back(side);
    }
    t.wallLayers = r.integer("wall_layers");
    t.dummyLayers = r.integer("dummy_layers");
    checkSolidLayers(s, t.solidLayers(), file, "/tank/dummy_layers");
    s.tank = t;
  }
  auto forEach = [&](const char* key, const char* sectionName, auto&& f) {
    const json& items = top.has(key) ? top.raw(key) : json::array();
    if (!items.is_array())
      throw InputError(file, std::string("/") + key, "expected an array, got " + typeName(items));
    for (std::size_t i = 0; i < items.size(); ++i) {
      const std::string ptr = std::string("/") + key + "/" + std::to_string(i);
      f(SectionReader(items[i], ptr, section(sectionName), file, dim), ptr);
    }
  };
  forEach("fluid", "/fluid/*", [&](const SectionReader& r, const std::string&) {
    FluidBox f;
    f.box = readBox(r, file, dim);
    if (auto v = r.vector("velocity")) f.velocity = *v;
    s.fluid.push_back(f);
  });
  forEach("inflow", "/inflow/*", [&](const SectionReader& r, const std::string& ptr) {
    Inflow in;
    in.zone = readBox(r, file, dim);
    in.velocity = r.requiredVector("velocity");
    int axes = 0;
    for (int a = 0; a < dim; ++a) axes += in.velocity[a] != 0.0;
    if (axes != 1)
      throw InputError(file, ptr + "/velocity",
                       "expected a velocity along exactly one axis (normal to the face)");
    in.start = r.number("start");
    if (auto e = r.optionalNumber("end")) in.end = *e;
    if (!(in.end > in.start)) throw InputError(file, ptr + "/end", "expected end > start");
    const int axis = [&] {
      int a = 0;
      while (in.velocity[a] == 0.0) ++a;
      return a;
    }();
    if (in.zone.max[axis] - in.zone.min[axis] < s.l0)
      throw InputError(file, ptr, "the zone must be at least l0 long along the velocity");
    for (int a = 0; a < dim; ++a)
      if (a != axis && in.zone.max[a] - in.zone.min[a] < s.l0)
        throw InputError(file, ptr, "the inflow face is narrower than one particle spacing l0");
    s.inflows.push_back(in);
  });
  forEach("bodies", "/bodies/*", [&](const SectionReader& r, const std::string& ptr) {
    Body b;
    b.name = r.text("name");
    if (b.name.empty()) b.name = "body " + std::to_string(s.bodies.size());
    const std::string shape = r.word("shape");
    b.shape = shape == "box" ? BodyShape::Box : shape == "sphere" ? BodyShape::Sphere : BodyShape::Capsule;
    if (b.shape == BodyShape::Box) {
      const auto size = r.vector("size");
      if (!size) throw InputError(file, ptr + "/size", "a box body needs its size");
      if (size->head(dim).minCoeff() <= 0)
        throw InputError(file, ptr + "/size", "expected positive edge lengths");
      b.size = *size;
    } else {
      const auto radius = r.optionalNumber("radius");
      if (!radius) throw InputError(file, ptr + "/radius", "a " + shape + " body needs its radius");
      b.radius = *radius;
      if (b.shape == BodyShape::Capsule) b.length = r.optionalNumber("length").value_or(0.0);
    }
    if (auto density = r.optionalNumber("density")) {
      if (r.has("path"))
        throw InputError(file, ptr + "/path",
                         "a floating body starts at a position (and velocity), not on a path");
      b.density = *density;
    }
    if (r.has("path")) {
      if (r.has("position") || r.has("velocity"))
        throw InputError(file, ptr + "/path", "give a path, or a position (and velocity), not both");
      const json& path = r.raw("path");
      if (!path.is_array() || path.empty())
        throw InputError(file, ptr + "/path", "expected an array of keyframes, got " + typeName(path));
      for (std::size_t k = 0; k < path.size(); ++k) {
        const std::string at = ptr + "/path/" + std::to_string(k);
        const SectionReader key(path[k], at, section("/bodies/*/path/*"), file, dim);
        BodyKeyframe f;
        f.time = key.number("t");
        f.position = key.requiredVector("position");
        if (!b.path.empty() && !(f.time > b.path.back().time))
          throw InputError(file, at + "/t", "keyframe times must increase strictly");
        b.path.push_back(f);
      }
    } else {
      const auto position = r.vector("position");
      if (!position) throw InputError(file, ptr + "/position", "a body needs its position (or a path)");
      b.path.push_back({0.0, *position});
      if (auto v = r.vector("velocity")) b.velocity = *v;
    }
    // As for boxes: water on two sides of a part thinner than the distance walls' reach would see itself.
    const double reach = (std::max(s.reGradient, s.reLaplacian) - 1.0) * s.l0;
    const double thinnest = 2.0 * b.halfExtent(dim).head(dim).minCoeff();
    if (thinnest < reach) {
      std::ostringstream m;
      m << "the body is " << thinnest << " m thick, thinner than the distance walls' reach (" << reach
        << " m: the largest radius less l0): the water on its two sides would see each other through it";
      throw InputError(file, ptr, m.str());
    }
    s.bodies.push_back(b);
  });
  if (!s.bodies.empty() && s.walls != WallModel::Distance)
    throw InputError(
        file, "/bodies",
        "moving bodies need distance walls (\"walls\": \"distance\"): particle walls cannot move");
  forEach("outflow", "/outflow/*",
          [&](const SectionReader& r, const std::string&) { s.outflows.push_back(readBox(r, file, dim)); });
  {
    const std::string folder = [&] {
      const auto slash = file.find_last_of('/');
      return slash == std::string::npos ? std::string() : file.substr(0, slash + 1);
    }();
    const json& meshes = top.has("meshes") ? top.raw("meshes") : json::array();
    if (dim == 2 && meshes.is_array() && !meshes.empty())
      throw InputError(file, "/meshes", "solid meshes need a 3D scene; 2D scenes use /obstacles");
    forEach("meshes", "/meshes/*", [&](const SectionReader& r, const std::string& ptr) {
      SolidMesh m;
      const std::string name = r.text("file");
      if (name.empty()) throw InputError(file, ptr + "/file", "expected a file name");
      m.file = name[0] == '/' ? name : folder + name;
      if (!std::ifstream(m.file)) throw InputError(file, ptr + "/file", "cannot open mesh file " + m.file);
      m.name = r.text("name");
      if (m.name.empty()) {
        const auto slash = name.find_last_of('/');
        m.name = name.substr(slash == std::string::npos ? 0 : slash + 1);
        m.name = m.name.substr(0, m.name.find_last_of('.'));
      }
      m.scale = r.number("scale");
      m.fileUpY = r.word("up") == "y";
      if (auto t = r.vector("translate")) m.translation = *t;
      if (auto c = r.vector("colour")) {
        if (c->minCoeff() < 0 || c->maxCoeff() > 1)
          throw InputError(file, ptr + "/colour", "expected three numbers from 0 to 1");
        m.colour = *c;
      }
      m.wallLayers = r.integer("wall_layers");
      m.dummyLayers = r.integer("dummy_layers");
      checkSolidLayers(s, m.wallLayers + m.dummyLayers, file, ptr + "/dummy_layers");
      s.meshes.push_back(m);
    });
  }
  if (s.fluid.empty() && s.inflows.empty())
    throw InputError(file, "/fluid", "the scene has no water: give fluid boxes or an inflow");
  forEach("obstacles", "/obstacles/*", [&](const SectionReader& r, const std::string& ptr) {
    s.obstacles.push_back(readBox(r, file, dim));
    // Distance walls: water on two sides of a thin solid would see itself through it (particles rest
    // l0/2 from each face, and the operators reach the largest radius).
    const double thickness = (s.obstacles.back().max - s.obstacles.back().min).head(dim).minCoeff();
    const double reach = (std::max(s.reGradient, s.reLaplacian) - 1.0) * s.l0;
    if (s.walls == WallModel::Distance && thickness < reach) {
      std::ostringstream m;
      m << "the solid box is " << thickness << " m thick, thinner than the distance walls' reach (" << reach
        << " m: the largest radius less l0): the water on its two sides would see each other "
        << "through it; make it thicker or use \"walls\": \"particles\"";
      throw InputError(file, ptr, m.str());
    }
  });

  // Geometry checks: fluid inside the tank, not overlapping obstacles or other fluid.
  const double eps = 1e-9 * s.l0;
  for (std::size_t i = 0; i < s.fluid.size(); ++i) {
    const std::string ptr = "/fluid/" + std::to_string(i);
    if (s.tank && !contains(s.tank->inner, s.fluid[i].box, dim, eps))
      throw InputError(file, ptr, "fluid box lies outside the tank's inner box /tank");
    for (std::size_t k = 0; k < s.obstacles.size(); ++k)
      if (overlaps(s.fluid[i].box, s.obstacles[k], dim))
        throw InputError(file, ptr, "fluid box overlaps the solid box /obstacles/" + std::to_string(k));
    for (std::size_t k = 0; k < i; ++k)
      if (overlaps(s.fluid[i].box, s.fluid[k].box, dim))
        throw InputError(file, ptr, "fluid box overlaps /fluid/" + std::to_string(k));
    const double minSize = (s.fluid[i].box.max - s.fluid[i].box.min).head(dim).minCoeff();
    if (minSize < s.l0) throw InputError(file, ptr, "fluid box is thinner than one particle spacing l0");
  }

  // Domain: given, or the solids' extent with an open top's height again above it.
  if (top.has("domain")) {
    const SectionReader r(top.raw("domain"), "/domain", section("/domain"), file, dim);
    s.domain = readBox(r, file, dim);
  } else if (s.fluid.empty() || !s.meshes.empty()) {
    throw InputError(file, "/domain",
                     "missing required section: a scene with meshes or without fluid boxes gives its domain");
  } else {
    Box d = s.fluid.front().box;
    auto grow = [&](const Box& b, double margin) {
      d.min = d.min.cwiseMin(b.min - Eigen::Vector3d::Constant(margin));
      d.max = d.max.cwiseMax(b.max + Eigen::Vector3d::Constant(margin));
    };
    for (const auto& f : s.fluid) grow(f.box, 0.0);
    for (const auto& o : s.obstacles) grow(o, 0.0);
    if (s.tank) {
      const double wall = (s.tank->solidLayers() + 1) * s.l0;
      Box t = s.tank->inner;
      const Eigen::Vector3d size = t.max - t.min;
      for (Side side : s.tank->open) {
        const int axis = sideAxis(side, dim);
        const bool upper = sideIsUpper(side);
        (upper ? t.max : t.min)[axis] += (upper ? 1.0 : -1.0) * size[axis];
      }
      grow(t, wall);
    } else {
      grow(d, 4 * s.l0);
    }
    for (int k = dim; k < 3; ++k) d.min[k] = d.max[k] = 0.0;
    s.domain = d;
  }
  for (std::size_t i = 0; i < s.fluid.size(); ++i)
    if (!contains(s.domain, s.fluid[i].box, dim, eps))
      throw InputError(file, "/fluid/" + std::to_string(i), "fluid box lies outside /domain");
  for (std::size_t i = 0; i < s.inflows.size(); ++i)
    if (!contains(s.domain, s.inflows[i].zone, dim, eps))
      throw InputError(file, "/inflow/" + std::to_string(i), "inflow zone lies outside /domain");
  return s;
}

Eigen::Vector3d Body::centreAt(double t) const {
  if (path.size() == 1) return path.front().position + t * velocity;
  if (t <= path.front().time) return path.front().position;
  if (t >= path.back().time) return path.back().position;
  const auto next = std::upper_bound(path.begin(), path.end(), t,
                                     [](double time, const BodyKeyframe& k) { return time < k.time; });
  const BodyKeyframe& a = *(next - 1);
  const BodyKeyframe& b = *next;
  const double f = (t - a.time) / (b.time - a.time);
  return (1.0 - f) * a.position + f * b.position;
}

Eigen::Vector3d Body::velocityAt(double t) const {
  if (path.size() == 1) return velocity;
  if (t < path.front().time || t >= path.back().time) return Eigen::Vector3d::Zero();
  const auto next = std::upper_bound(path.begin(), path.end(), t,
                                     [](double time, const BodyKeyframe& k) { return time < k.time; });
  const BodyKeyframe& a = *(next - 1);
  const BodyKeyframe& b = *next;
  return (b.position - a.position) / (b.time - a.time);
}

double Body::distance(const Eigen::Vector3d& local, int dim) const {
  switch (shape) {
    case BodyShape::Box: {
      // Outside: the distance to the box; inside: minus the distance to the nearest face.
      double outside = 0.0, inside = -std::numeric_limits<double>::infinity();
      for (int a = 0; a < dim; ++a) {
        const double d = std::abs(local[a]) - 0.5 * size[a];
        outside += d > 0 ? d * d : 0.0;
        inside = std::max(inside, d);
      }
      return outside > 0 ? std::sqrt(outside) : inside;
    }
    case BodyShape::Sphere:
    case BodyShape::Capsule: {
      // The distance to the capsule's segment along the up axis (a point for a sphere), less the radius.
      const int up = dim - 1;
      const double half = shape == BodyShape::Capsule ? 0.5 * length : 0.0;
      double r2 = 0.0;
      for (int a = 0; a < dim; ++a) {
        const double c = a == up ? local[a] - std::clamp(local[a], -half, half) : local[a];
        r2 += c * c;
      }
      return std::sqrt(r2) - radius;
    }
  }
  return 0.0;
}

double Body::volume(int dim) const {
  const double pi = 3.14159265358979323846;
  switch (shape) {
    case BodyShape::Box:
      return dim == 2 ? size.x() * size.y() : size.x() * size.y() * size.z();
    case BodyShape::Sphere:
      return dim == 2 ? pi * radius * radius : 4.0 / 3.0 * pi * radius * radius * radius;
    case BodyShape::Capsule:
      return dim == 2 ? pi * radius * radius + 2.0 * radius * length
                      : 4.0 / 3.0 * pi * radius * radius * radius + pi * radius * radius * length;
  }
  return 0.0;
}

Eigen::Vector3d Body::halfExtent(int dim) const {
  Eigen::Vector3d h = Eigen::Vector3d::Zero();
  for (int a = 0; a < dim; ++a)
    h[a] = shape == BodyShape::Box
               ? 0.5 * size[a]
               : radius + (shape == BodyShape::Capsule && a == dim - 1 ? 0.5 * length : 0.0);
  return h;
}

Scene loadScene(const std::string& path) {
  if (std::filesystem::is_directory(path)) throw InputError(path, "", "a folder, not a scene file");
  std::ifstream in(path);
  if (!in) throw InputError(path, "", "cannot open scene file (missing or unreadable)");
  std::stringstream buffer;
  buffer << in.rdbuf();
  return parseScene(buffer.str(), path);
}

std::string sceneParameterTable() {
  std::ostringstream out;
  for (const auto& s : schema()) {
    out << "### `" << (*s.pointer ? s.pointer : "/") << "`\n\n" << s.description << "\n\n";
    out << "| key | type | unit | default | description |\n|---|---|---|---|---|\n";
    for (const auto& p : s.params) {
      std::string type = kindName(p.kind);
      if (!p.words.empty()) type += ": " + joinWords(p.words);
      if (p.kind == Kind::Number || p.kind == Kind::Integer) {
        std::ostringstream range;
        if (p.min > -kInf) range << (p.minExclusive ? " > " : " >= ") << p.min;
        if (p.max < kInf) range << ", <= " << p.max;
        type += range.str();
      }
      out << "| `" << p.key << "` | " << type << " | " << p.unit << " | "
          << (p.defaultText ? std::string("`") + p.defaultText + "`" : std::string("required")) << " | "
          << p.description << " |\n";
    }
    out << "\n";
  }
  return out.str();
}

const char* toString(PressureSource s) {
  switch (s) {
    case PressureSource::Derived:
      return "derived";
    case PressureSource::Density:
      return "density";
    case PressureSource::Divergence:
      return "divergence";
    case PressureSource::Mixed:
      return "mixed";
  }
  return "?";
}
const char* toString(DensityEstimate d) {
  return d == DensityEstimate::Deformation ? "deformation" : "number-density";
}
const char* toString(SolverKind k) {
  switch (k) {
    case SolverKind::Cholmod:
      return "cholmod";
    case SolverKind::Iccg:
      return "iccg";
    case SolverKind::DeflatedCg:
      break;
  }
  return "deflated-cg";
}
std::vector<std::string> solverWords() {
  std::vector<std::string> words;
  for (SolverKind kind : kSolverKinds) words.emplace_back(toString(kind));
  return words;
}

SolverKind solverKindFromWord(const std::string& word) {
  for (SolverKind kind : kSolverKinds)
    if (word == toString(kind)) return kind;
  throw std::invalid_argument("unknown pressure solver \"" + word + "\"");
}

}  // namespace mpscave::sim
