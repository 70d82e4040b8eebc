#pragma once
// SQLite helpers shared by the session store and the study store (one file,
// two sets of tables): a prepared statement with typed binds and columns,
// Exec, and a write transaction. Internal to common/; errors are StoreError
// naming the file.

#include <sqlite3.h>

#include <cstdint>
#include <string>
#include <variant>
#include <vector>

#include "common/session_store.h"

namespace cred::sqlite {

using Value = std::variant<std::monostate, int64_t, double, std::string, std::vector<uint8_t>>;

[[noreturn]] inline void Fail(sqlite3* db, const std::string& path, const std::string& what) {
  throw StoreError("session store '" + path + "': " + what + ": " +
                   (db != nullptr ? sqlite3_errmsg(db) : "out of memory"));
}

// One prepared statement; finalised on scope exit.
class Statement {
 public:
  Statement(sqlite3* db, const std::string& path, const char* sql) : db_(db), path_(path) {
    if (sqlite3_prepare_v2(db, sql, -1, &stmt_, nullptr) != SQLITE_OK) {
      Fail(db, path, std::string("preparing \"") + sql + "\"");
    }
  }
  ~Statement() { sqlite3_finalize(stmt_); }
  Statement(const Statement&) = delete;
  Statement& operator=(const Statement&) = delete;

  Statement& Bind(int index, const Value& value) {
    int rc = SQLITE_OK;
    if (std::holds_alternative<std::monostate>(value)) {
      rc = sqlite3_bind_null(stmt_, index);
    } else if (const auto* i = std::get_if<int64_t>(&value)) {
      rc = sqlite3_bind_int64(stmt_, index, *i);
    } else if (const auto* d = std::get_if<double>(&value)) {
      rc = sqlite3_bind_double(stmt_, index, *d);
    } else if (const auto* s = std::get_if<std::string>(&value)) {
      rc = sqlite3_bind_text(stmt_, index, s->data(), static_cast<int>(s->size()),
                             SQLITE_TRANSIENT);
    } else {
      const auto& b = std::get<std::vector<uint8_t>>(value);
      // A zero-length blob with a null pointer would bind NULL.
      static const uint8_t kEmpty = 0;
      rc = sqlite3_bind_blob(stmt_, index, b.empty() ? &kEmpty : b.data(),
                             static_cast<int>(b.size()), SQLITE_TRANSIENT);
    }
    if (rc != SQLITE_OK) Fail(db_, path_, "binding parameter " + std::to_string(index));
    return *this;
  }

  Statement& BindAll(const std::vector<Value>& values) {
    for (size_t i = 0; i < values.size(); ++i) Bind(static_cast<int>(i + 1), values[i]);
    return *this;
  }

  // True when a row is available, false when done.
  bool Step() {
    const int rc = sqlite3_step(stmt_);
    if (rc == SQLITE_ROW) return true;
    if (rc == SQLITE_DONE) return false;
    Fail(db_, path_, std::string("executing \"") + sqlite3_sql(stmt_) + "\"");
  }

  void Reset() {
    sqlite3_reset(stmt_);
    sqlite3_clear_bindings(stmt_);
  }

  bool IsNull(int col) const { return sqlite3_column_type(stmt_, col) == SQLITE_NULL; }
  int64_t Int(int col) const { return sqlite3_column_int64(stmt_, col); }
  double Real(int col) const { return sqlite3_column_double(stmt_, col); }
  std::string Text(int col) const {
    const auto* text = sqlite3_column_text(stmt_, col);
    return text == nullptr
               ? std::string()
               : std::string(reinterpret_cast<const char*>(text),
                             static_cast<size_t>(sqlite3_column_bytes(stmt_, col)));
  }
  std::vector<uint8_t> Blob(int col) const {
    const auto* data = static_cast<const uint8_t*>(sqlite3_column_blob(stmt_, col));
    const int size = sqlite3_column_bytes(stmt_, col);
    return data == nullptr ? std::vector<uint8_t>() : std::vector<uint8_t>(data, data + size);
  }
  Value Column(int col) const {
    switch (sqlite3_column_type(stmt_, col)) {
      case SQLITE_NULL: return std::monostate();
      case SQLITE_INTEGER: return Int(col);
      case SQLITE_FLOAT: return Real(col);
      case SQLITE_TEXT: return Text(col);
      default: return Blob(col);
    }
  }

 private:
  sqlite3* db_;
  const std::string& path_;
  sqlite3_stmt* stmt_ = nullptr;
};

inline void Exec(sqlite3* db, const std::string& path, const char* sql) {
  char* error = nullptr;
  if (sqlite3_exec(db, sql, nullptr, nullptr, &error) != SQLITE_OK) {
    const std::string message = error != nullptr ? error : sqlite3_errmsg(db);
    sqlite3_free(error);
    throw StoreError("session store '" + path + "': executing \"" + sql + "\": " + message);
  }
}

// BEGIN IMMEDIATE takes the write lock up front, so a transaction never fails
// half-way because another writer got in first. Rolls back unless committed.
class Transaction {
 public:
  Transaction(sqlite3* db, const std::string& path) : db_(db), path_(path) {
    Exec(db_, path_, "BEGIN IMMEDIATE");
  }
  ~Transaction() {
    if (!committed_) sqlite3_exec(db_, "ROLLBACK", nullptr, nullptr, nullptr);
  }
  void Commit() {
    Exec(db_, path_, "COMMIT");
    committed_ = true;
  }

 private:
  sqlite3* db_;
  const std::string& path_;
  bool committed_ = false;
};

}  // namespace cred::sqlite
