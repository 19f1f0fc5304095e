// A bounds check of a NetCDF classic header (CDF-1, the 64-bit-offset CDF-2
// and the 64-bit-data CDF-5 formats, Unidata's "NetCDF Classic Format
// Specification") against the file's length, before NetCDF-C reads it.
// NetCDF-C 4.9 allocates what a header declares: a 500-byte file that
// claims an attribute of 2^31 characters, or 10^9 attributes, makes nc_open
// take gigabytes of memory (measured: 13.7 GB) before it fails. Every count,
// name and attribute value the header declares must lie inside the file,
// so that a corrupt or truncated file is refused at once, naming the byte
// at fault. Files that are not classic (NetCDF-4/HDF5) are left to the
// library.
#pragma once

#include <filesystem>
#include <string>

namespace rowflow::calibration {

// Empty when the file is not a classic NetCDF file or its header is within
// the file; else what is wrong, e.g. "NetCDF header: attribute 'units' of
// variable 2 declares 2147483647 values of 1 byte at byte 212, past the
// file's end (488 bytes)". Throws nothing; an unreadable file gives "".
std::string ClassicHeaderError(const std::filesystem::path& path);

}  // namespace rowflow::calibration
