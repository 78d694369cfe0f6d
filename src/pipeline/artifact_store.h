// What stages hand to each other within one run: named, typed, immutable values (the volume, masks,
// meshes ...). A stage declares the names it consumes and produces; the runner checks the chain before
// any work, so a missing artifact is a configuration error, not a crash halfway through.
#pragma once

#include <any>
#include <map>
#include <memory>
#include <string>

#include "core/error.h"

namespace ivorybill::pipeline {

class ArtifactStore {
 public:
  template <class T>
  void put(const std::string& name, T value) {
    items_[name] = std::make_shared<const T>(std::move(value));
  }
  template <class T>
  const T& get(const std::string& name) const {
    auto it = items_.find(name);
    if (it == items_.end()) throw Error("internal: artifact '" + name + "' was not produced");
    const auto* p = std::any_cast<std::shared_ptr<const T>>(&it->second);
    if (!p) throw Error("internal: artifact '" + name + "' has another type");
    return **p;
  }
  bool has(const std::string& name) const { return items_.count(name) > 0; }

 private:
  std::map<std::string, std::any> items_;
};

}  // namespace ivorybill::pipeline
