// A look as nlohmann JSON, for the bindings (a Python dict becomes JSON without a text round
// trip, so NaN reaches the validation as NaN). Everyone else uses look.h's text functions.
#pragma once

#include <nlohmann/json.hpp>

#include "look.h"

namespace lanteri {

Look look_from_json(const nlohmann::ordered_json& j);
nlohmann::ordered_json look_json(const Look& look);
// `p` with the globals an object names (e.g. keyword arguments): keys, types and ranges checked.
StyleParams with_globals(StyleParams p, const nlohmann::ordered_json& globals);

}  // namespace lanteri
