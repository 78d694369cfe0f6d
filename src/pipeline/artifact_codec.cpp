#include "pipeline/artifact_codec.h"

#include <cstring>
#include <memory>
#include <type_traits>
#include <vector>

#include <fmt/format.h>
#include <nlohmann/json.hpp>

#include "core/error.h"
#include "core/image.h"
#include "core/plane.h"
#include "core/tri_mesh.h"
#include "fem/fem_model.h"
#include "motion/motion_cycle.h"
#include "pipeline/stages/bone_outputs.h"
#include "pipeline/stages/patagium_models.h"
#include "pipeline/stages/rig_input.h"
#include "pipeline/stages/stages.h"
#include "rig/rig_model.h"
#include "volume/hu_statistics.h"

namespace ivorybill::pipeline {
namespace {

constexpr std::string_view kMagic = "ivorybill-artifact/1\n";

class ByteWriter {
 public:
  explicit ByteWriter(const std::string& type) { out_.append(kMagic).append(type).push_back('\n'); }
  template <class T>
  void pod(const T& v) {
    static_assert(std::is_trivially_copyable_v<T>);
    out_.append(reinterpret_cast<const char*>(&v), sizeof v);
  }
  template <class T>
  void array(const std::vector<T>& v) {
    static_assert(std::is_trivially_copyable_v<T>);
    pod(static_cast<std::uint64_t>(v.size()));
    out_.append(reinterpret_cast<const char*>(v.data()), v.size() * sizeof(T));
  }
  void text(const std::string& s) {
    pod(static_cast<std::uint64_t>(s.size()));
    out_.append(s);
  }
  std::string take() { return std::move(out_); }

 private:
  std::string out_;
};

class ByteReader {
 public:
  ByteReader(std::string_view bytes, const std::string& type, std::string what)
      : bytes_(bytes), what_(std::move(what)) {
    const std::string head = std::string(kMagic) + type + "\n";
    if (bytes_.substr(0, head.size()) != head)
      throw InvalidInputError(fmt::format("{}: not a cached '{}' artifact (wrong header)", what_, type));
    pos_ = head.size();
  }
  template <class T>
  T pod() {
    T v;
    need(sizeof v);
    std::memcpy(&v, bytes_.data() + pos_, sizeof v);
    pos_ += sizeof v;
    return v;
  }
  template <class T>
  std::vector<T> array(std::uint64_t expected_max) {
    static_assert(std::is_trivially_copyable_v<T>);
    const auto n = pod<std::uint64_t>();
    if (n > expected_max) fail(fmt::format("{} elements where at most {} fit", n, expected_max));
    need(n * sizeof(T));
    std::vector<T> v(n);
    if (n > 0) std::memcpy(v.data(), bytes_.data() + pos_, n * sizeof(T));  // an empty vector's data() may be null
    pos_ += n * sizeof(T);
    return v;
  }
  std::string text() {
    const auto n = pod<std::uint64_t>();
    need(n);
    std::string s(bytes_.substr(pos_, n));
    pos_ += n;
    return s;
  }
  void finish() const {
    if (pos_ != bytes_.size()) fail(fmt::format("{} bytes left over", bytes_.size() - pos_));
  }
  std::uint64_t remaining() const { return bytes_.size() - pos_; }

 private:
  void need(std::uint64_t n) const {
    if (n > bytes_.size() - pos_) fail("truncated");
  }
  [[noreturn]] void fail(const std::string& why) const {
    throw InvalidInputError(fmt::format("{}: cached artifact is damaged: {}", what_, why));
  }
  std::string_view bytes_;
  std::size_t pos_ = 0;
  std::string what_;
};

template <class T>
const T* held(const std::any& a) {
  const auto* p = std::any_cast<std::shared_ptr<const T>>(&a);
  return p ? p->get() : nullptr;
}

template <class T>
ArtifactCodec codec(std::string type, std::function<void(const T&, ByteWriter&)> write,
                    std::function<T(ByteReader&)> read) {
  ArtifactCodec c;
  c.type = type;
  c.holds = [](const std::any& a) { return held<T>(a) != nullptr; };
  c.encode = [type, write](const std::any& a) {
    ByteWriter w(type);
    write(*held<T>(a), w);
    return w.take();
  };
  c.decode = [type, read](std::string_view bytes, const std::string& what) {
    ByteReader r(bytes, type, what);
    T value = read(r);
    r.finish();
    return std::any(std::make_shared<const T>(std::move(value)));
  };
  return c;
}

// A count read before its elements: more than the bytes left cannot be right (every element takes one byte at least).
std::uint64_t read_count(ByteReader& r, const char* what) {
  const auto n = r.pod<std::uint64_t>();
  if (n > r.remaining()) throw InvalidInputError(fmt::format("cached {}: damaged count", what));
  return n;
}

template <class T>
std::vector<T> read_array(ByteReader& r) {
  return r.array<T>(r.remaining() / sizeof(T));
}

void write_fem_model(const fem::FemModel& m, ByteWriter& w) {
  w.array(m.nodes);
  w.array(m.tets);
  w.pod(static_cast<std::uint64_t>(m.element_sets.size()));
  for (const fem::ElementSet& e : m.element_sets) {
    w.text(e.name);
    w.text(e.material);
    w.array(e.elements);
  }
  w.pod(static_cast<std::uint64_t>(m.node_sets.size()));
  for (const fem::NodeSet& n : m.node_sets) {
    w.text(n.name);
    w.array(n.nodes);
  }
  w.pod(static_cast<std::uint64_t>(m.materials.size()));
  for (const fem::NeoHookean& mat : m.materials) {
    w.text(mat.name);
    w.pod(mat.c10_mpa);
    w.pod(mat.d1_per_mpa);
    w.text(mat.source);
  }
  w.pod(static_cast<std::uint64_t>(m.steps.size()));
  for (const fem::LoadStep& step : m.steps) {
    w.text(step.name);
    w.pod(static_cast<std::uint64_t>(step.displacement_mm.size()));
    for (const auto& [set, u] : step.displacement_mm) {
      w.text(set);
      w.array(u);
    }
  }
  w.pod(static_cast<std::uint64_t>(m.prescribed_components.size()));
  for (const auto& [set, components] : m.prescribed_components) {
    w.text(set);
    w.pod(components);
  }
}

fem::FemModel read_fem_model(ByteReader& r) {
  fem::FemModel m;
  m.nodes = read_array<glm::dvec3>(r);
  m.tets = read_array<fem::Tet4>(r);
  m.element_sets.resize(read_count(r, "FEM model"));
  for (fem::ElementSet& e : m.element_sets) {
    e.name = r.text();
    e.material = r.text();
    e.elements = read_array<std::int32_t>(r);
  }
  m.node_sets.resize(read_count(r, "FEM model"));
  for (fem::NodeSet& n : m.node_sets) {
    n.name = r.text();
    n.nodes = read_array<std::int32_t>(r);
  }
  m.materials.resize(read_count(r, "FEM model"));
  for (fem::NeoHookean& mat : m.materials) {
    mat.name = r.text();
    mat.c10_mpa = r.pod<double>();
    mat.d1_per_mpa = r.pod<double>();
    mat.source = r.text();
  }
  m.steps.resize(read_count(r, "FEM model"));
  for (fem::LoadStep& step : m.steps) {
    step.name = r.text();
    for (std::uint64_t k = read_count(r, "FEM model"); k > 0; --k) {
      std::string set = r.text();
      step.displacement_mm[set] = read_array<glm::dvec3>(r);
    }
  }
  for (std::uint64_t k = read_count(r, "FEM model"); k > 0; --k) {
    std::string set = r.text();
    m.prescribed_components[set] = r.pod<std::array<bool, 3>>();
  }
  fem::validate(m);  // a damaged entry is refused, never solved
  return m;
}

void write_geometry(const ImageGeometry& g, ByteWriter& w) {
  for (auto d : g.dims) w.pod(d);
  w.pod(g.spacing);
  w.pod(g.origin);
  w.pod(g.direction);
}
ImageGeometry read_geometry(ByteReader& r) {
  ImageGeometry g;
  for (auto& d : g.dims) d = r.pod<std::int64_t>();
  g.spacing = r.pod<glm::dvec3>();
  g.origin = r.pod<glm::dvec3>();
  g.direction = r.pod<glm::dmat3>();
  return g;
}

template <class T>
ArtifactCodec image_codec(std::string type) {
  return codec<Image<T>>(
      std::move(type),
      [](const Image<T>& im, ByteWriter& w) {
        write_geometry(im.geometry, w);
        w.array(im.voxels);
      },
      [](ByteReader& r) {
        Image<T> im;
        im.geometry = read_geometry(r);
        im.voxels = r.array<T>(r.remaining() / sizeof(T));
        if (static_cast<std::int64_t>(im.voxels.size()) != im.geometry.voxel_count())
          throw InvalidInputError("cached image: voxel count does not match its dimensions");
        return im;
      });
}

const std::vector<ArtifactCodec>& codecs() {
  static const std::vector<ArtifactCodec> all = [] {
    std::vector<ArtifactCodec> v;
    v.push_back(image_codec<std::int16_t>("volume"));
    v.push_back(image_codec<std::uint8_t>("label_map"));
    v.push_back(codec<TriMesh>(
        "tri_mesh",
        [](const TriMesh& m, ByteWriter& w) {
          w.array(m.vertices);
          w.array(m.triangles);
        },
        [](ByteReader& r) {
          TriMesh m;
          m.vertices = r.array<glm::dvec3>(r.remaining() / sizeof(glm::dvec3));
          m.triangles = r.array<std::array<std::int32_t, 3>>(r.remaining() / sizeof(std::array<std::int32_t, 3>));
          if (const std::string problem = vertex_index_problem(m); !problem.empty())
            throw InvalidInputError("cached mesh: " + problem);
          return m;
        }));
    v.push_back(codec<Plane>(
        "plane",
        [](const Plane& p, ByteWriter& w) {
          w.pod(p.normal);
          w.pod(p.point);
        },
        [](ByteReader& r) {
          Plane p;
          p.normal = r.pod<glm::dvec3>();
          p.point = r.pod<glm::dvec3>();
          return p;
        }));
    v.push_back(codec<rig::Rig>(
        "rig", [](const rig::Rig& rig, ByteWriter& w) { w.text(rig::rig_to_json(rig).dump()); },
        [](ByteReader& r) {
          const auto j = nlohmann::json::parse(r.text(), nullptr, false);
          if (j.is_discarded()) throw InvalidInputError("cached rig: damaged JSON");
          return rig::rig_from_json(j);
        }));
    v.push_back(codec<motion::MotionCycle>(
        "motion_cycle", [](const motion::MotionCycle& m, ByteWriter& w) { w.text(motion::motion_to_json(m).dump()); },
        [](ByteReader& r) {
          const auto j = nlohmann::json::parse(r.text(), nullptr, false);
          if (j.is_discarded()) throw InvalidInputError("cached motion cycle: damaged JSON");
          return motion::motion_from_json(j);
        }));
    v.push_back(codec<stages::SecondPose>(
        "second_pose",
        [](const stages::SecondPose& p, ByteWriter& w) {
          w.text(p.scan);
          w.pod(static_cast<std::uint64_t>(p.joint_centres.size()));
          for (const auto& [joint, centre] : p.joint_centres) {
            w.text(joint);
            w.pod(centre);
          }
        },
        [](ByteReader& r) {
          stages::SecondPose p;
          p.scan = r.text();
          for (std::uint64_t k = read_count(r, "second pose"); k > 0; --k) {
            std::string joint = r.text();
            p.joint_centres[joint] = r.pod<glm::dvec3>();
          }
          return p;
        }));
    v.push_back(codec<stages::PatagiumModels>(
        "patagium_models",
        [](const stages::PatagiumModels& wings, ByteWriter& w) {
          w.pod(static_cast<std::uint64_t>(wings.size()));
          for (const stages::WingPatagium& wing : wings) {
            w.text(wing.side);
            write_fem_model(wing.model.model, w);
            w.pod(wing.model.max_rotation_deg);
            w.pod(static_cast<std::uint64_t>(wing.model.attached.size()));
            for (const std::string& bone : wing.model.attached) w.text(bone);
            w.pod(wing.model.chord_start);
            w.pod(wing.model.chord_end);
            w.pod(wing.rest);
            w.pod(wing.moved.has_value());
            if (wing.moved) w.pod(*wing.moved);
            w.array(wing.second_pose_fold_mm);
            w.pod(wing.axes);
          }
        },
        [](ByteReader& r) {
          stages::PatagiumModels wings(read_count(r, "patagium models"));
          for (stages::WingPatagium& wing : wings) {
            wing.side = r.text();
            wing.model.model = read_fem_model(r);
            wing.model.max_rotation_deg = r.pod<double>();
            wing.model.attached.resize(read_count(r, "patagium models"));
            for (std::string& bone : wing.model.attached) bone = r.text();
            wing.model.chord_start = r.pod<std::int32_t>();
            wing.model.chord_end = r.pod<std::int32_t>();
            wing.rest = r.pod<fem::WingJointCentres>();
            if (r.pod<bool>()) wing.moved = r.pod<fem::WingJointCentres>();
            wing.second_pose_fold_mm = read_array<glm::dvec3>(r);
            wing.axes = r.pod<rig::SpecimenAxes>();
          }
          return wings;
        }));
    v.push_back(codec<std::vector<stages::NamedBoneMesh>>(
        "bone_meshes",
        [](const std::vector<stages::NamedBoneMesh>& bones, ByteWriter& w) {
          w.pod(static_cast<std::uint64_t>(bones.size()));
          for (const stages::NamedBoneMesh& b : bones) {
            w.pod(b.label);
            w.text(b.name);
            w.pod(b.colour);
            w.array(b.mesh.vertices);
            w.array(b.mesh.triangles);
          }
        },
        [](ByteReader& r) {
          const auto n = r.pod<std::uint64_t>();
          if (n > r.remaining()) throw InvalidInputError("cached bone meshes: damaged count");
          std::vector<stages::NamedBoneMesh> bones(n);
          for (stages::NamedBoneMesh& b : bones) {
            b.label = r.pod<std::uint8_t>();
            b.name = r.text();
            b.colour = r.pod<glm::dvec3>();
            b.mesh.vertices = r.array<glm::dvec3>(r.remaining() / sizeof(glm::dvec3));
            b.mesh.triangles =
                r.array<std::array<std::int32_t, 3>>(r.remaining() / sizeof(std::array<std::int32_t, 3>));
            if (const std::string problem = vertex_index_problem(b.mesh); !problem.empty())
              throw InvalidInputError("cached bone mesh: " + problem);
          }
          return bones;
        }));
    v.push_back(codec<stages::Thresholds>(
        "thresholds", [](const stages::Thresholds& t, ByteWriter& w) { w.pod(t); },
        [](ByteReader& r) { return r.pod<stages::Thresholds>(); }));
    v.push_back(codec<volume::HuStatistics>(
        "hu_statistics",
        [](const volume::HuStatistics& s, ByteWriter& w) {
          // The text parts as JSON; the numbers as they are, so a restored histogram is bit-identical.
          nlohmann::json bands = nlohmann::json::array();
          for (const auto& [name, f] : s.band_fractions) bands.push_back({name, f});
          w.text(bands.dump());
          w.pod(s.voxel_count);
          w.pod(s.voxel_volume_mm3);
          w.pod(s.min_hu);
          w.pod(s.max_hu);
          w.pod(s.mean_hu);
          w.pod(s.std_hu);
          std::vector<double> percent;
          std::vector<int> hu;
          for (const auto& [p, h] : s.percentiles) percent.push_back(p), hu.push_back(h);
          w.array(percent);
          w.array(hu);
          w.pod(s.histogram_first_hu);
          w.pod(s.bin_width_hu);
          w.array(s.histogram);
        },
        [](ByteReader& r) {
          volume::HuStatistics s;
          const auto bands = nlohmann::json::parse(r.text(), nullptr, false);
          if (!bands.is_array()) throw InvalidInputError("cached HU statistics: damaged band list");
          for (const auto& b : bands) s.band_fractions.emplace_back(b.at(0).get<std::string>(), b.at(1).get<double>());
          s.voxel_count = r.pod<std::int64_t>();
          s.voxel_volume_mm3 = r.pod<double>();
          s.min_hu = r.pod<int>();
          s.max_hu = r.pod<int>();
          s.mean_hu = r.pod<double>();
          s.std_hu = r.pod<double>();
          const auto percent = r.array<double>(r.remaining() / sizeof(double));
          const auto hu = r.array<int>(r.remaining() / sizeof(int));
          if (percent.size() != hu.size()) throw InvalidInputError("cached HU statistics: damaged percentiles");
          for (std::size_t i = 0; i < hu.size(); ++i) s.percentiles.emplace_back(percent[i], hu[i]);
          s.histogram_first_hu = r.pod<int>();
          s.bin_width_hu = r.pod<int>();
          s.histogram = r.array<std::int64_t>(r.remaining() / sizeof(std::int64_t));
          return s;
        }));
    return v;
  }();
  return all;
}

}  // namespace

const ArtifactCodec* codec_for(const std::any& value) {
  for (const auto& c : codecs())
    if (c.holds(value)) return &c;
  return nullptr;
}

const ArtifactCodec* codec_named(const std::string& type) {
  for (const auto& c : codecs())
    if (c.type == type) return &c;
  return nullptr;
}

}  // namespace ivorybill::pipeline
