#include "engine/output.hpp"

#include "engine/error.hpp"
#include "engine/files.hpp"

#include <hdf5.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <sstream>

namespace pmf {

template <int D>
void OutputFrame::mesh(const std::string& name, const Grid<D>& g, const MeshView<D>& v, int c0, int ncomp) {
    require(ncomp >= 1 && ncomp <= 3 && c0 + ncomp <= v.ncomp, "OutputFrame::mesh", "field '", name,
            "': components ", c0, "..", c0 + ncomp - 1, " of ", v.ncomp);
    MeshBlock b;
    b.name = name;
    b.dim = D;
    b.ncomp = ncomp == 1 ? 1 : 3;
    for (int d = 0; d < D; ++d) b.n[d] = g.n[d], b.origin[d] = g.lo[d], b.spacing[d] = g.h[d];
    const std::size_t nodes = g.nodes();
    b.data.assign(nodes * b.ncomp, 0.0);
    std::size_t k = 0;
    for_each_node<D>(g.n, [&](const Index<D>& i) {
        for (int c = 0; c < ncomp; ++c) b.data[k * b.ncomp + c] = v.at(c0 + c, i);
        ++k;
    });
    meshes.push_back(std::move(b));
}

template <int D>
void OutputFrame::particles(const std::array<const real*, D>& pos, std::size_t n,
                            const std::vector<std::pair<std::string, std::vector<const real*>>>& fields) {
    ParticleBlock p;
    p.count = n;
    p.position.assign(3 * n, 0.0);
    for (std::size_t i = 0; i < n; ++i)
        for (int d = 0; d < D; ++d) p.position[3 * i + d] = pos[d][i];
    for (const auto& [name, comps] : fields) {
        ParticleBlock::Field f{name, comps.size() == 1 ? 1 : 3, {}};
        f.data.assign(n * f.ncomp, 0.0);
        for (std::size_t i = 0; i < n; ++i)
            for (std::size_t c = 0; c < comps.size(); ++c) f.data[i * f.ncomp + c] = comps[c][i];
        p.fields.push_back(std::move(f));
    }
    parts = std::move(p);
}

template <int D>
void OutputFrame::picture(const std::string& name, const std::string& label, const Grid<D>& g, const MeshView<D>& v,
                          int c, ColourMap map, std::optional<std::array<double, 2>> range) {
    static_assert(D >= 2 || D == 1, "");
    Picture p;
    p.name = name;
    p.label = label;
    p.map = map;
    p.range = range;
    if constexpr (D == 1) {
        return; // 1D drivers draw their own plots
    } else {
        p.nx = g.n[0], p.ny = g.n[1];
        p.lo = {g.lo[0], g.lo[1]};
        p.hi = {g.lo[0] + (g.n[0] - 1) * g.h[0], g.lo[1] + (g.n[1] - 1) * g.h[1]};
        p.values.resize(std::size_t(p.nx) * p.ny);
        for (int j = 0; j < p.ny; ++j)
            for (int i = 0; i < p.nx; ++i) {
                Index<D> idx{};
                idx[0] = i, idx[1] = j;
                if constexpr (D == 3) idx[2] = g.n[2] / 2;
                p.values[std::size_t(j) * p.nx + i] = v.at(c, idx);
            }
        pictures.push_back(std::move(p));
    }
}

#define PMF_INSTANTIATE(D)                                                                                          \
    template void OutputFrame::mesh<D>(const std::string&, const Grid<D>&, const MeshView<D>&, int, int);          \
    template void OutputFrame::particles<D>(const std::array<const real*, D>&, std::size_t,                         \
                                            const std::vector<std::pair<std::string, std::vector<const real*>>>&); \
    template void OutputFrame::picture<D>(const std::string&, const std::string&, const Grid<D>&, const MeshView<D>&, \
                                          int, ColourMap, std::optional<std::array<double, 2>>);
PMF_INSTANTIATE(1)
PMF_INSTANTIATE(2)
PMF_INSTANTIATE(3)
#undef PMF_INSTANTIATE

// ------------------------------------------------------------------------------------ HDF5

namespace {

struct H5 {
    hid_t id;
    herr_t (*close)(hid_t);
    H5(hid_t i, herr_t (*c)(hid_t), const char* what) : id(i), close(c) {
        require(i >= 0, "OutputWriter", "HDF5 failed: ", what);
    }
    ~H5() { close(id); }
};

void write_dataset(hid_t loc, const std::string& name, const std::vector<hsize_t>& dims, const double* data) {
    H5 space(H5Screate_simple(int(dims.size()), dims.data(), nullptr), H5Sclose, "dataspace");
    H5 set(H5Dcreate2(loc, name.c_str(), H5T_IEEE_F64LE, space.id, H5P_DEFAULT, H5P_DEFAULT, H5P_DEFAULT), H5Dclose,
           name.c_str());
    require(H5Dwrite(set.id, H5T_NATIVE_DOUBLE, H5S_ALL, H5S_ALL, H5P_DEFAULT, data) >= 0, "OutputWriter",
            "writing dataset ", name);
}

std::vector<hsize_t> mesh_dims(const MeshBlock& b) {
    std::vector<hsize_t> d;
    for (int k = std::max(2, b.dim) - 1; k >= 0; --k) d.push_back(hsize_t(b.n[k])); // 1D: one row
    if (b.ncomp > 1) d.push_back(hsize_t(b.ncomp));
    return d;
}

std::string dims_text(const std::vector<hsize_t>& d) {
    std::string s;
    for (auto v : d) {
        if (!s.empty()) s += ' ';
        s += std::to_string(v);
    }
    return s;
}

std::string fmt(double v) {
    char b[32];
    std::snprintf(b, sizeof b, "%.17g", v);
    return b;
}

} // namespace

OutputWriter::OutputWriter(std::string dir) : m_dir(std::move(dir)) { make_directories(m_dir); }

void OutputWriter::write(const OutputFrame& f, long step, double time) {
    char name[64];
    std::snprintf(name, sizeof name, "fields_%08ld.h5", step);
    const std::string file = m_dir + "/" + name, tmp = file + ".tmp";
    if (!f.meshes.empty() || f.parts) {
        H5E_auto2_t old_func;
        void* old_data;
        H5Eget_auto2(H5E_DEFAULT, &old_func, &old_data);
        H5Eset_auto2(H5E_DEFAULT, nullptr, nullptr);
        {
            H5 fid(H5Fcreate(tmp.c_str(), H5F_ACC_TRUNC, H5P_DEFAULT, H5P_DEFAULT), H5Fclose, tmp.c_str());
            H5 mg(H5Gcreate2(fid.id, "/mesh", H5P_DEFAULT, H5P_DEFAULT, H5P_DEFAULT), H5Gclose, "/mesh");
            for (const auto& b : f.meshes) write_dataset(mg.id, b.name, mesh_dims(b), b.data.data());
            if (f.parts) {
                H5 pg(H5Gcreate2(fid.id, "/particles", H5P_DEFAULT, H5P_DEFAULT, H5P_DEFAULT), H5Gclose, "/particles");
                const auto& p = *f.parts;
                write_dataset(pg.id, "position", {hsize_t(p.count), 3}, p.position.data());
                for (const auto& fl : p.fields) {
                    std::vector<hsize_t> d{hsize_t(p.count)};
                    if (fl.ncomp > 1) d.push_back(3);
                    write_dataset(pg.id, fl.name, d, fl.data.data());
                }
            }
        }
        H5Eset_auto2(H5E_DEFAULT, old_func, old_data);
        commit_file(tmp, file);
        Entry e{step, time, name, {}, 0, {}};
        for (const auto& b : f.meshes) {
            MeshBlock m = b;
            m.data.clear();
            e.meshes.push_back(std::move(m));
        }
        if (f.parts) {
            e.particles = f.parts->count;
            for (const auto& fl : f.parts->fields) e.particle_fields.emplace_back(fl.name, fl.ncomp);
        }
        // A restarted run rewrites frames it had already written: replace, do not duplicate.
        std::erase_if(m_entries, [&](const Entry& x) { return x.step >= step; });
        m_entries.push_back(std::move(e));
        write_index();
    }
    if (!f.pictures.empty()) {
        make_directories(m_dir + "/pictures");
        for (const auto& p : f.pictures) {
            char pn[128];
            std::snprintf(pn, sizeof pn, "%s_%08ld.png", p.name.c_str(), step);
            write_png(p, time, m_dir + "/pictures/" + pn);
        }
    }
}

void OutputWriter::write_index() const {
    std::ostringstream x;
    x << "<?xml version=\"1.0\" ?>\n<Xdmf Version=\"3.0\">\n  <Domain>\n";
    auto collection = [&](const char* cname, bool particles) {
        x << "    <Grid Name=\"" << cname << "\" GridType=\"Collection\" CollectionType=\"Temporal\">\n";
        for (const auto& e : m_entries) {
            if (particles ? e.particles == 0 : e.meshes.empty()) continue;
            x << "      <Grid Name=\"" << cname << "_" << e.step << "\" GridType=\"Uniform\">\n";
            x << "        <Time Value=\"" << fmt(e.time) << "\"/>\n";
            if (!particles) {
                const auto& m0 = e.meshes.front();
                // XDMF has no 1D co-rectilinear mesh: a 1D mesh is written as 2D with one row.
                const int tdim = std::max(2, m0.dim);
                std::vector<hsize_t> nd;
                for (int k = tdim - 1; k >= 0; --k) nd.push_back(hsize_t(m0.n[k]));
                const bool three = m0.dim == 3;
                x << "        <Topology TopologyType=\"" << (three ? "3DCoRectMesh" : "2DCoRectMesh") << "\" Dimensions=\""
                  << dims_text(nd) << "\"/>\n";
                x << "        <Geometry GeometryType=\"" << (three ? "ORIGIN_DXDYDZ" : "ORIGIN_DXDY") << "\">\n";
                std::string o, s;
                for (int k = tdim - 1; k >= 0; --k) o += fmt(m0.origin[k]) + " ", s += fmt(m0.spacing[k]) + " ";
                x << "          <DataItem Dimensions=\"" << tdim << "\" Format=\"XML\">" << o << "</DataItem>\n";
                x << "          <DataItem Dimensions=\"" << tdim << "\" Format=\"XML\">" << s << "</DataItem>\n";
                x << "        </Geometry>\n";
                for (const auto& b : e.meshes) {
                    x << "        <Attribute Name=\"" << b.name << "\" AttributeType=\""
                      << (b.ncomp == 1 ? "Scalar" : "Vector") << "\" Center=\"Node\">\n";
                    x << "          <DataItem Dimensions=\"" << dims_text(mesh_dims(b))
                      << "\" NumberType=\"Float\" Precision=\"8\" Format=\"HDF\">" << e.file << ":/mesh/" << b.name
                      << "</DataItem>\n        </Attribute>\n";
                }
            } else {
                x << "        <Topology TopologyType=\"Polyvertex\" NumberOfElements=\"" << e.particles << "\"/>\n";
                x << "        <Geometry GeometryType=\"XYZ\">\n          <DataItem Dimensions=\"" << e.particles
                  << " 3\" NumberType=\"Float\" Precision=\"8\" Format=\"HDF\">" << e.file
                  << ":/particles/position</DataItem>\n        </Geometry>\n";
                for (const auto& [n, c] : e.particle_fields) {
                    x << "        <Attribute Name=\"" << n << "\" AttributeType=\"" << (c == 1 ? "Scalar" : "Vector")
                      << "\" Center=\"Node\">\n          <DataItem Dimensions=\"" << e.particles << (c == 1 ? "" : " 3")
                      << "\" NumberType=\"Float\" Precision=\"8\" Format=\"HDF\">" << e.file << ":/particles/" << n
                      << "</DataItem>\n        </Attribute>\n";
                }
            }
            x << "      </Grid>\n";
        }
        x << "    </Grid>\n";
    };
    collection("mesh", false);
    bool any_particles = false;
    for (const auto& e : m_entries) any_particles = any_particles || e.particles > 0;
    if (any_particles) collection("particles", true);
    x << "  </Domain>\n</Xdmf>\n";
    const std::string s = x.str();
    write_atomically(m_dir + "/fields.xdmf", [&](std::ostream& os) { os << s; });
}

std::string OutputWriter::state() const {
    std::ostringstream os;
    os.precision(17);
    for (const auto& e : m_entries) {
        os << "frame " << e.step << " " << e.time << " " << e.file << " " << e.particles << " " << e.meshes.size()
           << " " << e.particle_fields.size() << "\n";
        for (const auto& m : e.meshes) {
            os << m.name << " " << m.dim << " " << m.ncomp;
            for (int k = 0; k < 3; ++k) os << " " << m.n[k] << " " << m.origin[k] << " " << m.spacing[k];
            os << "\n";
        }
        for (const auto& [n, c] : e.particle_fields) os << n << " " << c << "\n";
    }
    return os.str();
}

void OutputWriter::restore(const std::string& state, long up_to_step) {
    m_entries.clear();
    std::istringstream is(state);
    std::string word;
    while (is >> word) {
        Entry e;
        std::size_t nm = 0, npf = 0;
        is >> e.step >> e.time >> e.file >> e.particles >> nm >> npf;
        for (std::size_t k = 0; k < nm; ++k) {
            MeshBlock m;
            is >> m.name >> m.dim >> m.ncomp;
            for (int a = 0; a < 3; ++a) is >> m.n[a] >> m.origin[a] >> m.spacing[a];
            e.meshes.push_back(m);
        }
        for (std::size_t k = 0; k < npf; ++k) {
            std::string n;
            int c;
            is >> n >> c;
            e.particle_fields.emplace_back(n, c);
        }
        if (e.step <= up_to_step) m_entries.push_back(std::move(e));
    }
}

} // namespace pmf
