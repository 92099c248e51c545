#pragma once
// The flight log: one include for the format, the record types and schemas, the writer and the reader.
#include "core/log/crc32.hpp"
#include "core/log/format.hpp"
#include "core/log/reader.hpp"
#include "core/log/records.hpp"
#include "core/log/schema.hpp"
#include "core/log/writer.hpp"
