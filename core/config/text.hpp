#pragma once
// Internal: how numbers, strings and rules are spelled in problems and in the docs. One place, so
// a range reads the same in an error message and in docs/parameters.md.
#include <cstdint>
#include <string>
#include <string_view>

#include "core/config/schema.hpp"

namespace gatsbi::config::text {

// Shortest text that reads back to the same double ("0.1", "95", "1e+30", "nan", "-inf").
std::string number(double v);
std::string integer(std::int64_t v);
// The same, spelled as a TOML float: "100.0" rather than "100".
std::string floatLiteral(double v);

// A string as a TOML basic string: quotes, escapes; longer than max_chars is cut and marked "...".
std::string quoted(std::string_view s, std::size_t max_chars = 48);

// A key from the file made safe for one line: control and non-ASCII bytes become \xNN, long keys
// are cut.
std::string printableKey(std::string_view key);

// " deg", or "" when the unit is empty.
std::string unitSuffix(std::string_view unit);

// What the rule allows, without the type: "[0, 89] deg", "one of strongest, last, dual",
// "one of 9600, 19200, ... Bd", "true or false", "an IPv4 address a.b.c.d".
std::string allowed(const Rule& rule, bool with_unit = true);

// What a value must be, with its type, for wrong-type messages: "an integer in [1, 1000] Hz",
// "a number in [0, 89] deg", "one of strongest, last, dual", "an array of [x, y, z] triples ...".
std::string expected(const Rule& rule);

// A value spelled as TOML, exactly ("20.0", "\"log\"", "\"strongest\"", "[[0.0, 0.0, 5.0]]"):
// loading the text gives the same value back.
std::string tomlLiteral(const Value& value, const Rule& rule);

// "int", "float", "bool", "string", "enum", "vec3 list".
std::string_view typeName(ValueType type);

}  // namespace gatsbi::config::text
