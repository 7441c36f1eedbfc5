// The installed table library: a table written as CSV reads back bit for bit, and a column in the
// deprecated spelling is found under the convention's name.
#include <iostream>

#include <gpcomp/table/csv.hpp>

int main() {
  gpcomp::table::Table table{{"t", "q_1"}, Eigen::MatrixXd(2, 2)};
  table.values << 0.0, 0.1, 0.01, 1.0 / 3.0;
  const std::string text = gpcomp::table::format_csv(table, "table_consumer");
  const gpcomp::table::CsvColumns back = gpcomp::table::parse_csv_columns(text, "text", {"t", "q_1"});
  const gpcomp::table::CsvColumns old = gpcomp::table::parse_csv_columns("t,q1\n0,1\n", "old", {"q_1"});
  std::cout << text << "old spelling: " << old.respelled.size() << " column found as " << old.respelled[0].found << '\n';
  return back.values == table.values && old.values(0, 0) == 1.0 ? 0 : 1;
}
