// Artifacts to bytes and back, for the stage cache: one codec per artifact type (volumes and label maps,
// meshes, planes, thresholds, HU statistics). The bytes start with a magic line and the type's name, so a
// file of another type or a truncated one is an error, never a wrong value. Numbers are stored as this
// machine holds them (little-endian, IEEE doubles); a cache is local to its machine or cluster.
#pragma once

#include <any>
#include <functional>
#include <string>
#include <string_view>

namespace ivorybill::pipeline {

struct ArtifactCodec {
  std::string type;  // stable name stored in cache entries: "volume", "label_map", "tri_mesh", ...
  std::function<bool(const std::any&)> holds;
  std::function<std::string(const std::any&)> encode;
  // Throws InvalidInputError naming `what` (a file) when the bytes are not a whole artifact of this type.
  std::function<std::any(std::string_view bytes, const std::string& what)> decode;
};

// The codec for a value held in an ArtifactStore (a std::shared_ptr<const T> in a std::any), or nullptr
// when its type has none: a stage producing such a value is not cached.
const ArtifactCodec* codec_for(const std::any& value);
// The codec of a type name from a cache entry, or nullptr.
const ArtifactCodec* codec_named(const std::string& type);

}  // namespace ivorybill::pipeline
