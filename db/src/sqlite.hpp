#pragma once
// A thin RAII layer over the SQLite3 C API: one Connection per thread, prepared statements
// cached by their SQL text, and an IMMEDIATE transaction guard (write transactions take the
// write lock up front, so that two processes never deadlock upgrading a read lock).
#include <cstdint>
#include <memory>
#include <optional>
#include <string>
#include <string_view>
#include <unordered_map>

struct sqlite3;
struct sqlite3_stmt;

namespace pneuforce::db::sql {

// A failed SQLite call on a database that is otherwise fine (busy beyond the timeout, disk
// full, a constraint): a runtime_error naming the file and SQLite's message.
[[noreturn]] void throw_error(sqlite3* db, const std::string& what);

class Statement {
 public:
  Statement(sqlite3* db, std::string_view sql);
  ~Statement();
  Statement(const Statement&) = delete;
  Statement& operator=(const Statement&) = delete;

  Statement& bind(int index, double value);
  Statement& bind(int index, std::int64_t value);
  Statement& bind(int index, int value) { return bind(index, static_cast<std::int64_t>(value)); }
  Statement& bind(int index, std::string_view text);
  Statement& bind(int index, const char* text) { return bind(index, std::string_view(text)); }
  Statement& bind(int index, const std::string& text) { return bind(index, std::string_view(text)); }
  Statement& bind_blob(int index, std::string_view bytes);
  // Without a copy: `bytes` must stay valid until the statement is reset (run() resets).
  Statement& bind_blob_static(int index, const void* bytes, std::size_t size);
  Statement& bind_null(int index);
  template <class T>
  Statement& bind(int index, const std::optional<T>& value) {
    return value ? bind(index, *value) : bind_null(index);
  }

  bool step();   // true while a row is available; throws on error
  void run();    // step to completion, then reset
  void reset();  // ready for new bindings

  bool is_null(int column) const;
  double real(int column) const;  // NULL reads as NaN (SQLite stores NaN as NULL)
  std::int64_t integer(int column) const;
  std::string text(int column) const;
  std::string blob(int column) const;
  // The bytes in place, valid until the next step() or reset().
  std::string_view blob_view(int column) const;
  std::optional<double> optional_real(int column) const;
  std::optional<std::int64_t> optional_integer(int column) const;

  sqlite3_stmt* raw() const { return stmt_; }

 private:
  sqlite3* db_;
  sqlite3_stmt* stmt_ = nullptr;
};

class Connection {
 public:
  // Opens (creating when missing) without touching the file's content: no pragma that writes
  // is issued here; apply_policy() does that once the file is known to be ours.
  explicit Connection(const std::string& path);
  ~Connection();
  Connection(const Connection&) = delete;
  Connection& operator=(const Connection&) = delete;

  // WAL, synchronous=NORMAL, foreign keys on; the busy timeout is set by the constructor.
  void apply_policy();
  void exec(const std::string& sql);
  // A cached prepared statement, reset and with cleared bindings.
  Statement& prepare(const std::string& sql);
  std::int64_t scalar_integer(const std::string& sql);
  int changes() const;
  sqlite3* raw() const { return db_; }
  const std::string& path() const { return path_; }

 private:
  std::string path_;
  sqlite3* db_ = nullptr;
  std::unordered_map<std::string, std::unique_ptr<Statement>> cache_;
};

// BEGIN IMMEDIATE ... COMMIT; rolls back unless commit() was called.
class Transaction {
 public:
  explicit Transaction(Connection& db);
  ~Transaction();
  Transaction(const Transaction&) = delete;
  Transaction& operator=(const Transaction&) = delete;
  void commit();

 private:
  Connection& db_;
  bool open_ = true;
};

inline constexpr int kBusyTimeoutMs = 10000;

}  // namespace pneuforce::db::sql
