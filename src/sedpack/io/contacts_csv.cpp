#include "sedpack/io/contacts_csv.hpp"

#include <fmt/format.h>

#include <cmath>
#include <stdexcept>
#include <string>

#include "sedpack/io/atomic_file.hpp"
#include "sedpack/io/csv_text.hpp"

namespace sedpack {

void write_contacts_csv(const Grains& g, const ContactList& contacts,
                        const std::filesystem::path& path) {
  const auto n = static_cast<std::int64_t>(g.size());
  for (std::size_t k = 0; k < contacts.size(); ++k) {
    const ContactRecord& c = contacts[k];
    if (c.i < 0 || c.i >= n || c.j < -1 || c.j >= n) {
      throw std::out_of_range(
          fmt::format("write_contacts_csv: contact {} has grain indices ({}, {}) outside [0, {})",
                      k, c.i, c.j, n));
    }
  }
  write_file_atomically(path, [&](std::ostream& os) {
    os << "i,j,xc,yc,zc,nx,ny,nz,overlap,fn,ft\n";
    std::string line;
    for (const ContactRecord& c : contacts) {
      line.clear();
      const std::int64_t jid = c.j < 0 ? -1 : g.id[static_cast<std::size_t>(c.j)];
      fmt::format_to(std::back_inserter(line), "{},{}", g.id[static_cast<std::size_t>(c.i)], jid);
      const double vals[] = {c.point.x(),  c.point.y(),  c.point.z(), c.normal.x(),
                             c.normal.y(), c.normal.z(), c.overlap,   c.fn};
      for (double v : vals) {
        line += ',';
        csv::append_double(line, v);
      }
      line += ',';
      if (!std::isnan(c.ft)) csv::append_double(line, c.ft);
      line += '\n';
      os << line;
    }
  });
}

}  // namespace sedpack
