// MATLAB .mat files in and out through libmatio (Debian's libmatio-dev, with HDF5 for v7.3).
#include <matio.h>

#include <cctype>
#include <cmath>
#include <cstdio>
#include <set>
#include <cstring>
#include <memory>
#include <mutex>

#include "pneuforce/core/error.hpp"
#include "pneuforce/db/mat_file.hpp"
#include "profiled_table.hpp"

namespace pneuforce::db {
namespace {

// matio reports its own faults on stderr; every one of ours becomes an InputError with the
// file's name instead, so its log goes nowhere.
void quiet_matio() {
  static std::once_flag once;
  std::call_once(once, [] { Mat_LogInitFunc("pneuforce", [](int, char*) {}); });
}

struct MatCloser {
  void operator()(mat_t* m) const { Mat_Close(m); }
};
struct VarFreer {
  void operator()(matvar_t* v) const { Mat_VarFree(v); }
};
using MatFile = std::unique_ptr<mat_t, MatCloser>;
using MatVar = std::unique_ptr<matvar_t, VarFreer>;

template <class T>
void append_as_double(const void* data, std::size_t n, std::vector<double>& out) {
  const T* p = static_cast<const T*>(data);
  for (std::size_t i = 0; i < n; ++i) out.push_back(static_cast<double>(p[i]));
}

// The numbers of a real numeric variable, in MATLAB's column-major order; false when the
// variable holds something else.
bool numbers_of(const matvar_t& v, std::vector<double>& out) {
  if (v.isComplex || !v.data || v.class_type < MAT_C_DOUBLE || v.class_type > MAT_C_UINT64) return false;
  std::size_t n = 1;
  for (int d = 0; d < v.rank; ++d) n *= v.dims[d];
  out.clear();
  out.reserve(n);
  switch (v.data_type) {
    case MAT_T_DOUBLE: append_as_double<double>(v.data, n, out); return true;
    case MAT_T_SINGLE: append_as_double<float>(v.data, n, out); return true;
    case MAT_T_INT8: append_as_double<std::int8_t>(v.data, n, out); return true;
    case MAT_T_UINT8: append_as_double<std::uint8_t>(v.data, n, out); return true;
    case MAT_T_INT16: append_as_double<std::int16_t>(v.data, n, out); return true;
    case MAT_T_UINT16: append_as_double<std::uint16_t>(v.data, n, out); return true;
    case MAT_T_INT32: append_as_double<std::int32_t>(v.data, n, out); return true;
    case MAT_T_UINT32: append_as_double<std::uint32_t>(v.data, n, out); return true;
    case MAT_T_INT64: append_as_double<std::int64_t>(v.data, n, out); return true;
    case MAT_T_UINT64: append_as_double<std::uint64_t>(v.data, n, out); return true;
    default: return false;
  }
}

std::string text_of(const matvar_t& v) {
  std::size_t n = 1;
  for (int d = 0; d < v.rank; ++d) n *= v.dims[d];
  std::string s;
  if (!v.data) return s;
  if (v.data_type == MAT_T_UINT16 || v.data_type == MAT_T_UTF16) {
    const auto* p = static_cast<const std::uint16_t*>(v.data);
    for (std::size_t i = 0; i < n; ++i) s += p[i] < 0x80 ? static_cast<char>(p[i]) : '?';
  } else {
    s.assign(static_cast<const char*>(v.data), n);
  }
  return s;
}

std::string dims_text(const matvar_t& v) {
  std::string s;
  for (int d = 0; d < v.rank; ++d) s += (d ? "x" : "") + std::to_string(v.dims[d]);
  return s;
}

std::string variable_list(mat_t* mat) {
  std::size_t n = 0;
  char** names = Mat_GetDir(mat, &n);
  std::string s;
  for (std::size_t i = 0; names && i < n && s.size() < 200; ++i) s += (i ? ", " : "") + std::string(names[i]);
  return n ? s : "none";
}

// One channel's raw numbers: a vector, or one column of a matrix.
std::vector<double> channel_numbers(mat_t* mat, const std::string& path, const ChannelMap& map, Channel c, const LogProfile& profile) {
  const std::string what = "variable '" + map.column + "' (the profile's channels." + std::string(to_string(c)) + ".variable, " +
                           profile.source + ":" + std::to_string(map.line) + ")";
  MatVar v(Mat_VarRead(mat, map.column.c_str()));
  if (!v) throw InputError(path + ": " + what + " is missing; the file has " + variable_list(mat));
  std::vector<double> all;
  if (!numbers_of(*v, all)) throw InputError(path + ": " + what + ": expected a real numeric array, found another class");
  if (v->rank != 2) throw InputError(path + ": " + what + ": expected a vector or a matrix, found " + dims_text(*v));
  const std::size_t rows = v->dims[0], cols = v->dims[1];
  if (map.index == 0) {
    if (rows != 1 && cols != 1) throw InputError(path + ": " + what + ": a " + dims_text(*v) + " matrix; expected a vector (or set column = k)");
    return all;
  }
  const auto col = static_cast<std::size_t>(map.index);
  if (col > cols) throw InputError(path + ": " + what + ": column " + std::to_string(col) + " asked, the matrix is " + dims_text(*v));
  return std::vector<double>(all.begin() + static_cast<std::ptrdiff_t>((col - 1) * rows), all.begin() + static_cast<std::ptrdiff_t>(col * rows));
}

void read_metadata_struct(mat_t* mat, const std::string& path, const LogProfile& profile, detail::ProfiledTable& table) {
  MatVar v(Mat_VarRead(mat, profile.metadata_struct.c_str()));
  if (!v) {
    if (profile.metadata_struct_required)
      throw InputError(path + ": variable '" + profile.metadata_struct + "' (the profile's [file] metadata_struct) is missing; the file has " + variable_list(mat));
    return;
  }
  if (v->class_type != MAT_C_STRUCT) throw InputError(path + ": variable '" + profile.metadata_struct + "': expected a struct of metadata");
  const unsigned n = Mat_VarGetNumberOfFields(v.get());
  char* const* names = Mat_VarGetStructFieldnames(v.get());
  for (unsigned i = 0; i < n; ++i) {
    matvar_t* field = Mat_VarGetStructFieldByIndex(v.get(), i, 0);
    if (!field) continue;
    std::vector<double> numbers;
    if (field->class_type == MAT_C_CHAR) table.file_metadata.emplace_back(names[i], text_of(*field));
    else if (numbers_of(*field, numbers) && numbers.size() == 1) table.file_metadata.emplace_back(names[i], format_number(numbers[0]));
  }
}

MatVar double_column(const std::string& name, const std::vector<double>& values) {
  std::size_t dims[2] = {values.size(), 1};
  return MatVar(Mat_VarCreate(name.c_str(), MAT_C_DOUBLE, MAT_T_DOUBLE, 2, dims, const_cast<double*>(values.data()), MAT_F_DONT_COPY_DATA));
}

// Two names that map to the same identifier get _2, _3, ...: MATLAB refuses a duplicate.
std::string unique_identifier(const std::string& name, std::set<std::string>& used) {
  const std::string base = matlab_identifier(name);
  std::string id = base;
  for (int n = 2; !used.insert(id).second; ++n) id = base.substr(0, 58) + "_" + std::to_string(n);
  return id;
}

}  // namespace

std::string matlab_identifier(const std::string& name) {
  std::string s;
  for (char c : name) s += (std::isalnum(static_cast<unsigned char>(c)) || c == '_') ? c : '_';
  if (s.empty() || !std::isalpha(static_cast<unsigned char>(s.front()))) s = "x" + s;
  return s.substr(0, 63);
}

namespace detail {

ProfiledTable read_mat_table(const std::string& path, const LogProfile& profile) {
  quiet_matio();
  MatFile mat(Mat_Open(path.c_str(), MAT_ACC_RDONLY));
  if (!mat) throw InputError(path + ": not a MATLAB .mat file this build reads (v5 or v7.3), or it cannot be opened");
  ProfiledTable table;
  table.source = path;
  const double period = profile.sample_period_s.value_or(0.0);
  std::size_t rows = 0;
  std::string first;
  for (std::size_t c = 0; c < kChannelCount; ++c) {
    const ChannelMap& map = profile.channels[c];
    if (!map.mapped) continue;
    const auto ch = static_cast<Channel>(c);
    std::vector<double> raw = channel_numbers(mat.get(), path, map, ch, profile);
    table.label[c] = "variable '" + map.column + "'" + (map.index ? " column " + std::to_string(map.index) : "");
    if (first.empty()) {
      rows = raw.size();
      first = table.label[c];
      if (rows == 0) throw InputError(path + ": " + first + " is empty; expected at least one sample");
    } else if (raw.size() != rows) {
      throw InputError(path + ": " + table.label[c] + " has " + std::to_string(raw.size()) + " samples but " + first + " has " +
                       std::to_string(rows) + "; expected every channel to have one per row");
    }
    auto& si = table.si[c];
    si.resize(rows);
    for (std::size_t k = 0; k < rows; ++k) {
      if (!std::isfinite(raw[k])) throw InputError(path + ": " + table.label[c] + " element " + std::to_string(k + 1) + ": expected a finite number");
      si[k] = to_si(map, raw[k], profile.ambient_pa, period);
      if (const std::string why = value_problem(ch, si[k]); !why.empty())
        throw InputError(path + ": " + table.label[c] + " element " + std::to_string(k + 1) + " (channel '" + to_string(ch) + "'): " + why +
                         " (the file has " + describe_raw(map, raw[k]) + ")");
    }
  }
  if (!profile.metadata_struct.empty()) read_metadata_struct(mat.get(), path, profile, table);
  return table;
}

}  // namespace detail

void write_mat_log(const RigLog& log, const std::string& path, MatVersion version) {
  quiet_matio();
  const std::string tmp = path + ".tmp";
  std::remove(tmp.c_str());
  {
    MatFile mat(Mat_CreateVer(tmp.c_str(), "pneuforce rig log 1", version == MatVersion::v73 ? MAT_FT_MAT73 : MAT_FT_MAT5));
    if (!mat) throw InputError(path + ": cannot create the .mat file");
    const auto compression = version == MatVersion::v5 ? MAT_COMPRESSION_ZLIB : MAT_COMPRESSION_NONE;
    std::set<std::string> used;
    for (std::size_t c = 0; c < log.columns.size(); ++c) {
      MatVar v = double_column(unique_identifier(log.columns[c], used), log.data[c]);
      if (!v || Mat_VarWrite(mat.get(), v.get(), compression) != 0) throw InputError(path + ": writing variable '" + log.columns[c] + "' failed");
    }
    std::vector<std::string> fields;
    std::set<std::string> used_fields;
    for (const auto& [key, value] : log.metadata) fields.push_back(unique_identifier(key, used_fields));
    std::vector<const char*> names;
    for (const auto& f : fields) names.push_back(f.c_str());
    names.push_back(nullptr);
    std::size_t one[2] = {1, 1};
    MatVar meta(Mat_VarCreateStruct2("meta", 2, one, names.data()));
    if (!meta) throw InputError(path + ": cannot build the metadata struct");
    for (std::size_t i = 0; i < log.metadata.size(); ++i) {
      const std::string& value = log.metadata[i].second;
      std::size_t dims[2] = {1, value.size()};
      matvar_t* field = Mat_VarCreate(nullptr, MAT_C_CHAR, MAT_T_UTF8, 2, dims, const_cast<char*>(value.data()), 0);
      if (!field) throw InputError(path + ": cannot store metadata '" + log.metadata[i].first + "'");
      Mat_VarSetStructFieldByIndex(meta.get(), i, 0, field);  // the struct owns the field now
    }
    if (Mat_VarWrite(mat.get(), meta.get(), compression) != 0) throw InputError(path + ": writing the metadata struct failed");
  }
  if (std::rename(tmp.c_str(), path.c_str()) != 0) throw InputError(path + ": cannot rename " + tmp + " into place");
}

}  // namespace pneuforce::db
