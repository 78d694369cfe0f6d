// The patagium's materials from a YAML file (configs/materials/patagium.yaml is the shipped one): per element
// set (SKIN, LIG_ELASTIC, LIG_COLLAGEN) the shear modulus mu_mpa, the bulk modulus k_mpa (MPa) and the values'
// source, turned into the neo-Hookean constants C10 = mu / 2 and D1 = 2 / K. The file states its units
// (`units: mm, N, MPa`), so that a file in other units is refused rather than read a thousand times off.
#pragma once

#include <cstdint>
#include <filesystem>
#include <string>

#include "fem/patagium_model.h"

namespace ivorybill::fem {

// Far above a materials file (the shipped one is under 3 kB), as the project's other configuration files are
// bounded: the file's size is checked before it is read.
inline constexpr std::uint64_t kMaxMaterialsFileBytes = 1u << 20;

// InvalidInputError naming the file (`where`), the material, the field, the value and the limit for: text that
// is not UTF-8 or not YAML, a missing or wrong `units`, a missing material, a missing field, a key given twice,
// an unknown key (the known ones listed), a value that is not a plain number, a modulus that is not finite and
// > 0, an empty source.
PatagiumMaterials patagium_materials_from_yaml(const std::string& text, const std::string& where);

// The same for a file: IOError when it cannot be read, InvalidInputError when it is larger than
// kMaxMaterialsFileBytes.
PatagiumMaterials read_patagium_materials(const std::filesystem::path& file);

}  // namespace ivorybill::fem
