// What stages hand to each other within one run: named, typed, immutable values (the volume, masks,
// meshes ...). A stage declares the names it consumes and produces; the runner checks the chain before
// any work, so a missing artifact is a configuration error, not a crash halfway through.
//
// The store also remembers which names were read and written since the last `start_tracking()`: the
// runner checks after each stage that it read only what it declares (a stage hash built from the
// declarations would otherwise miss an input, and the stage cache would hand out stale results), and
// the stage cache stores exactly what the stage wrote.
#pragma once

#include <any>
#include <map>
#include <memory>
#include <set>
#include <string>

#include "core/error.h"

namespace ivorybill::pipeline {

class ArtifactStore {
 public:
  template <class T>
  void put(const std::string& name, T value) {
    put_any(name, std::make_shared<const T>(std::move(value)));
  }
  template <class T>
  const T& get(const std::string& name) const {
    const auto* p = std::any_cast<std::shared_ptr<const T>>(&get_any(name));
    if (!p) throw Error("internal: artifact '" + name + "' has another type");
    return **p;
  }
  bool has(const std::string& name) const {
    read_.insert(name);
    return items_.count(name) > 0;
  }

  // Type-erased access for the stage cache: the any holds a std::shared_ptr<const T>.
  const std::any& get_any(const std::string& name) const {
    read_.insert(name);
    auto it = items_.find(name);
    if (it == items_.end()) throw Error("internal: artifact '" + name + "' was not produced");
    return it->second;
  }
  void put_any(const std::string& name, std::any value) {
    written_.insert(name);
    items_[name] = std::move(value);
  }

  void start_tracking() {
    read_.clear();
    written_.clear();
  }
  const std::set<std::string>& read_since_tracking() const { return read_; }
  const std::set<std::string>& written_since_tracking() const { return written_; }

 private:
  std::map<std::string, std::any> items_;
  mutable std::set<std::string> read_;
  std::set<std::string> written_;
};

}  // namespace ivorybill::pipeline
