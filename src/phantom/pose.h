// The two poses the phantom's wings are scanned in.
#pragma once

#include <string>

namespace ivorybill::phantom {

enum class Pose { tucked, spread };
std::string to_string(Pose p);
Pose parse_pose(const std::string& s);  // throws ConfigError listing allowed values

}  // namespace ivorybill::phantom
