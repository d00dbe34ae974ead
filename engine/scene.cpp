#include "engine/scene.hpp"

#include "engine/json.hpp"

#include <toml++/toml.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <sstream>

namespace pmf {

std::string_view to_string(KeyType t) {
    switch (t) {
    case KeyType::boolean: return "a boolean";
    case KeyType::integer: return "an integer";
    case KeyType::real: return "a number";
    case KeyType::string: return "a string";
    case KeyType::reals: return "an array of numbers";
    case KeyType::integers: return "an array of integers";
    case KeyType::strings: return "an array of strings";
    }
    return "?";
}

std::size_t edit_distance(std::string_view a, std::string_view b) {
    std::vector<std::size_t> prev(b.size() + 1), cur(b.size() + 1);
    for (std::size_t j = 0; j <= b.size(); ++j) prev[j] = j;
    for (std::size_t i = 1; i <= a.size(); ++i) {
        cur[0] = i;
        for (std::size_t j = 1; j <= b.size(); ++j)
            cur[j] = std::min({prev[j] + 1, cur[j - 1] + 1, prev[j - 1] + (a[i - 1] == b[j - 1] ? 0 : 1)});
        std::swap(prev, cur);
    }
    return prev[b.size()];
}

Schema& Schema::add(KeySpec k) {
    auto it = std::find_if(m_keys.begin(), m_keys.end(), [&](const KeySpec& s) { return s.path == k.path; });
    if (it != m_keys.end()) *it = std::move(k);
    else m_keys.push_back(std::move(k));
    return *this;
}
Schema& Schema::add(const Schema& o) {
    for (const auto& k : o.keys()) add(k);
    return *this;
}
const KeySpec* Schema::find(std::string_view path) const {
    for (const auto& k : m_keys)
        if (k.path == path) return &k;
    return nullptr;
}
std::string Schema::closest(std::string_view path) const {
    std::string best;
    std::size_t bd = ~std::size_t(0);
    const auto leaf = path.substr(path.rfind('.') == std::string_view::npos ? 0 : path.rfind('.') + 1);
    for (const auto& k : m_keys) {
        const std::string_view kl = std::string_view(k.path).substr(k.path.rfind('.') == std::string::npos ? 0 : k.path.rfind('.') + 1);
        const std::size_t d = std::min(edit_distance(path, k.path), edit_distance(leaf, kl) + (k.path == path ? 0 : 1));
        if (d < bd) bd = d, best = k.path;
    }
    return best;
}

// ------------------------------------------------------------------------------------------------

struct Scene::Impl {
    std::string file;
    toml::table table;
    std::map<std::string, std::string> origin; ///< path → location (absent: default)
    std::string driver;
    int dim = 0;

    std::string loc(const toml::source_region& r) const {
        std::ostringstream os;
        os << file << ":" << r.begin.line << ":" << r.begin.column;
        return os.str();
    }
    const toml::node* node(std::string_view path) const { return table.at_path(path).node(); }
};

namespace {

[[noreturn]] void scene_error(const std::string& where, std::string_view path, const std::string& what) {
    std::ostringstream os;
    os << where << ": ";
    if (!path.empty()) os << path << ": ";
    os << what;
    throw SceneError(os.str());
}

std::string describe(const toml::node& n) {
    std::ostringstream os;
    if (n.is_string()) os << '"' << n.value_or<std::string>("") << '"';
    else if (n.is_array() || n.is_table()) os << (n.is_array() ? "an array" : "a table");
    else if (n.is_boolean()) os << (n.value_or(false) ? "true" : "false");
    else if (n.is_integer()) os << n.value_or<long long>(0);
    else if (n.is_floating_point()) os << n.value_or(0.0);
    else os << "a date/time";
    return os.str();
}

bool type_matches(const toml::node& n, KeyType t) {
    auto all = [&](auto&& pred) {
        const auto* a = n.as_array();
        if (!a) return false;
        for (const auto& e : *a)
            if (!pred(e)) return false;
        return true;
    };
    switch (t) {
    case KeyType::boolean: return n.is_boolean();
    case KeyType::integer: return n.is_integer();
    case KeyType::real: return n.is_integer() || n.is_floating_point();
    case KeyType::string: return n.is_string();
    case KeyType::reals: return all([](const toml::node& e) { return e.is_integer() || e.is_floating_point(); });
    case KeyType::integers: return all([](const toml::node& e) { return e.is_integer(); });
    case KeyType::strings: return all([](const toml::node& e) { return e.is_string(); });
    }
    return false;
}

double as_double(const toml::node& n) {
    if (n.is_integer()) return double(n.value_or<long long>(0));
    return n.value_or<double>(0);
}

std::string bounds_text(const KeySpec& k) {
    std::ostringstream os;
    os.precision(15);
    if (k.min && k.max) os << "in " << (k.min_open ? "(" : "[") << *k.min << ", " << *k.max << (k.max_open ? ")" : "]");
    else if (k.min) os << (k.min_open ? "> " : ">= ") << *k.min;
    else if (k.max) os << (k.max_open ? "< " : "<= ") << *k.max;
    return os.str();
}

std::string choices_text(const KeySpec& k) {
    std::string s;
    for (const auto& c : k.choices) s += (s.empty() ? "" : ", ") + ("\"" + c + "\"");
    return s;
}

void check_number(const KeySpec& k, double v, const std::string& where) {
    if (!std::isfinite(v)) scene_error(where, k.path, "must be finite");
    const bool lo = !k.min || (k.min_open ? v > *k.min : v >= *k.min);
    const bool hi = !k.max || (k.max_open ? v < *k.max : v <= *k.max);
    if (!lo || !hi) {
        std::ostringstream os;
        os.precision(15);
        os << "must be " << bounds_text(k) << ", got " << v;
        scene_error(where, k.path, os.str());
    }
}
void check_choice(const KeySpec& k, const std::string& v, const std::string& where) {
    if (k.choices.empty()) return;
    if (std::find(k.choices.begin(), k.choices.end(), v) == k.choices.end())
        scene_error(where, k.path, "\"" + v + "\" is not allowed; allowed: " + choices_text(k));
}

void insert_value(toml::table& t, std::string_view path, const SceneValue& v) {
    toml::table* cur = &t;
    std::size_t start = 0;
    for (;;) {
        const auto dot = path.find('.', start);
        const std::string part(path.substr(start, dot == std::string_view::npos ? std::string_view::npos : dot - start));
        if (dot == std::string_view::npos) {
            std::visit(
                [&](const auto& x) {
                    using T = std::decay_t<decltype(x)>;
                    if constexpr (std::is_same_v<T, std::vector<double>> || std::is_same_v<T, std::vector<long long>> ||
                                  std::is_same_v<T, std::vector<std::string>>) {
                        toml::array a;
                        for (const auto& e : x) a.push_back(e);
                        cur->insert_or_assign(part, std::move(a));
                    } else {
                        cur->insert_or_assign(part, x);
                    }
                },
                v);
            return;
        }
        auto* sub = (*cur)[part].as_table();
        if (!sub) {
            cur->insert_or_assign(part, toml::table{});
            sub = (*cur)[part].as_table();
        }
        cur = sub;
        start = dot + 1;
    }
}

/// Collects leaf paths (arrays and values; tables recurse), with the source region of each key.
struct Leaf {
    std::string path;
    const toml::node* node;
    toml::source_region key;
};
void leaves(const toml::table& t, const std::string& prefix, std::vector<Leaf>& out) {
    for (const auto& [k, v] : t) {
        const std::string path = prefix.empty() ? std::string(k.str()) : prefix + "." + std::string(k.str());
        if (const auto* sub = v.as_table()) leaves(*sub, path, out);
        else out.push_back({path, &v, k.source()});
    }
}

} // namespace

Scene::Scene() : m(std::make_unique<Impl>()) {}
Scene::~Scene() = default;
Scene::Scene(const Scene& o) : m(std::make_unique<Impl>(*o.m)) {}
Scene& Scene::operator=(const Scene& o) {
    if (this != &o) *m = *o.m;
    return *this;
}
Scene::Scene(Scene&&) noexcept = default;
Scene& Scene::operator=(Scene&&) noexcept = default;

Scene Scene::load(const std::string& file, const std::vector<std::string>& overrides, const SchemaLookup& lookup) {
    std::ifstream in(file);
    if (!in) throw SceneError(file + ": cannot open the scene file");
    std::stringstream ss;
    ss << in.rdbuf();
    return parse(ss.str(), file, overrides, lookup);
}

Scene Scene::parse(std::string_view text, const std::string& name, const std::vector<std::string>& overrides,
                   const SchemaLookup& lookup) {
    Scene s;
    auto& I = *s.m;
    I.file = name;
    try {
        I.table = toml::parse(text, name);
    } catch (const toml::parse_error& e) {
        scene_error(I.loc(e.source()), "", std::string("TOML syntax error: ") + std::string(e.description()));
    }
    // Locations of everything in the file.
    std::vector<Leaf> all;
    leaves(I.table, "", all);
    for (const auto& l : all) I.origin[l.path] = I.loc(l.key);

    // Overrides: --set path=value, the value parsed as TOML (a bare word is taken as a string).
    for (const auto& o : overrides) {
        const auto eq = o.find('=');
        const std::string where = "--set " + o;
        if (eq == std::string::npos || eq == 0) scene_error(where, "", "expected --set path=value");
        const std::string path = o.substr(0, eq), value = o.substr(eq + 1);
        toml::table v;
        try {
            v = toml::parse("v = " + value);
        } catch (const toml::parse_error&) {
            v = toml::table{{"v", value}};
        }
        const toml::node& n = *v.get("v");
        SceneValue sv;
        if (n.is_boolean()) sv = n.value_or(false);
        else if (n.is_integer()) sv = n.value_or<long long>(0);
        else if (n.is_floating_point()) sv = n.value_or(0.0);
        else if (n.is_string()) sv = n.value_or<std::string>("");
        else if (const auto* a = n.as_array()) {
            if (a->is_homogeneous(toml::node_type::string)) {
                std::vector<std::string> x;
                for (const auto& e : *a) x.push_back(e.value_or<std::string>(""));
                sv = x;
            } else if (a->is_homogeneous(toml::node_type::integer)) {
                std::vector<long long> x;
                for (const auto& e : *a) x.push_back(e.value_or<long long>(0));
                sv = x;
            } else {
                std::vector<double> x;
                for (const auto& e : *a) x.push_back(as_double(e));
                sv = x;
            }
        } else {
            scene_error(where, path, "cannot parse the value");
        }
        insert_value(I.table, path, sv);
        I.origin[path] = where;
    }

    // Driver and schema.
    const toml::node* d = I.node("driver");
    if (!d) scene_error(I.file, "driver", "missing: every scene names its driver (driver = \"...\")");
    if (!d->is_string()) scene_error(s.where("driver"), "driver", "must be a string, got " + describe(*d));
    I.driver = d->value_or<std::string>("");
    std::string allowed;
    const Schema* schema = lookup(I.driver, allowed);
    if (!schema) scene_error(s.where("driver"), "driver", "unknown driver \"" + I.driver + "\"; allowed: " + allowed);

    // Dimension from domain.lo (when the schema has it).
    if (schema->find("domain.lo")) {
        const toml::node* lo = I.node("domain.lo");
        if (!lo) scene_error(I.file, "domain.lo", "missing: required (lower corner of the domain, one number per axis)");
        if (!lo->is_array() || lo->as_array()->empty() || lo->as_array()->size() > 3)
            scene_error(s.where("domain.lo"), "domain.lo", "must be an array of 1 to 3 numbers (one per axis)");
        I.dim = int(lo->as_array()->size());
    }

    // Every key given must be known, of the right type and in range.
    all.clear();
    leaves(I.table, "", all);
    for (const auto& leaf : all) {
        const std::string& path = leaf.path;
        const toml::node* n = leaf.node;
        const KeySpec* k = schema->find(path);
        const std::string where = s.where(path);
        if (!k) {
            const std::string near = schema->closest(path);
            scene_error(where, path, "unknown key for driver \"" + I.driver + "\"" +
                                         (near.empty() ? "" : "; did you mean \"" + near + "\"?"));
        }
        if (!type_matches(*n, k->type))
            scene_error(where, path, "must be " + std::string(to_string(k->type)) + ", got " + describe(*n));
        if (k->type == KeyType::real || k->type == KeyType::integer) check_number(*k, as_double(*n), where);
        if (k->type == KeyType::string) check_choice(*k, n->value_or<std::string>(""), where);
        if (const auto* a = n->as_array()) {
            const int want = k->length == -1 ? I.dim : k->length;
            if (want > 0 && int(a->size()) != want)
                scene_error(where, path, "must have " + std::to_string(want) + " elements" +
                                             (k->length == -1 ? " (one per axis)" : "") + ", got " + std::to_string(a->size()));
            for (const auto& e : *a) {
                if (k->type == KeyType::strings) check_choice(*k, e.value_or<std::string>(""), where);
                else check_number(*k, as_double(e), where);
            }
        }
    }
    // File paths: relative to the scene file's directory, else to the working directory; stored
    // absolute so the resolved scene (and a restart from it) finds the same file. A file in
    // neither place is stored as the path beside the scene, so that the driver's "cannot open"
    // names where the scene says it is, not a path under whatever directory the run started in.
    for (const auto& k : schema->keys()) {
        if (!k.is_file) continue;
        const toml::node* n = I.node(k.path);
        if (!n || !n->is_string()) continue;
        const std::filesystem::path given(n->value_or<std::string>(""));
        if (given.empty() || given.is_absolute()) continue;
        const std::filesystem::path beside = std::filesystem::path(name).parent_path() / given;
        std::error_code ec;
        const bool here = !std::filesystem::exists(beside, ec) && std::filesystem::exists(given, ec);
        const auto resolved = here ? std::filesystem::absolute(given, ec) : std::filesystem::weakly_canonical(beside, ec);
        insert_value(I.table, k.path, resolved.string());
    }
    // Required keys, then defaults.
    for (const auto& k : schema->keys()) {
        if (I.node(k.path) || (k.axis >= 0 && k.axis >= I.dim)) continue;
        if (k.required) scene_error(I.file, k.path, "missing: required (" + k.help + ")");
        if (k.fallback) insert_value(I.table, k.path, *k.fallback);
    }
    return s;
}

const std::string& Scene::driver() const { return m->driver; }
const std::string& Scene::file() const { return m->file; }
int Scene::dimension() const { return m->dim; }

namespace {
const toml::node& must(const toml::table& t, std::string_view path) {
    const toml::node* n = t.at_path(path).node();
    if (!n) throw Error("pmf::Scene: no value for '" + std::string(path) + "' (not in the schema?)");
    return *n;
}
} // namespace

bool Scene::get_bool(std::string_view p) const { return must(m->table, p).value_or(false); }
long long Scene::get_int(std::string_view p) const { return must(m->table, p).value_or<long long>(0); }
double Scene::get_real(std::string_view p) const { return as_double(must(m->table, p)); }
std::string Scene::get_string(std::string_view p) const { return must(m->table, p).value_or<std::string>(""); }
std::vector<double> Scene::get_reals(std::string_view p) const {
    std::vector<double> v;
    if (const auto* a = must(m->table, p).as_array())
        for (const auto& e : *a) v.push_back(as_double(e));
    return v;
}
std::vector<long long> Scene::get_ints(std::string_view p) const {
    std::vector<long long> v;
    if (const auto* a = must(m->table, p).as_array())
        for (const auto& e : *a) v.push_back(e.value_or<long long>(0));
    return v;
}
std::vector<std::string> Scene::get_strings(std::string_view p) const {
    std::vector<std::string> v;
    if (const auto* a = must(m->table, p).as_array())
        for (const auto& e : *a) v.push_back(e.value_or<std::string>(""));
    return v;
}
bool Scene::is_set(std::string_view p) const { return m->origin.count(std::string(p)) > 0; }
std::string Scene::where(std::string_view p) const {
    auto it = m->origin.find(std::string(p));
    return it == m->origin.end() ? m->file + " (default)" : it->second;
}
void Scene::fail(std::string_view path, const std::string& what) const { scene_error(where(path), path, what); }

std::string Scene::toml() const {
    std::ostringstream os;
    os << m->table;
    return os.str();
}

namespace {
void to_json(JsonWriter& w, const toml::node& n) {
    if (const auto* t = n.as_table()) {
        w.begin_object();
        for (const auto& [k, v] : *t) {
            w.key(k.str());
            to_json(w, v);
        }
        w.end_object();
    } else if (const auto* a = n.as_array()) {
        w.begin_array();
        for (const auto& e : *a) to_json(w, e);
        w.end_array();
    } else if (n.is_boolean()) {
        w.value(n.value_or(false));
    } else if (n.is_integer()) {
        w.value(n.value_or<long long>(0));
    } else if (n.is_floating_point()) {
        w.value(n.value_or(0.0));
    } else {
        w.value(n.value_or<std::string>(""));
    }
}
} // namespace

std::string Scene::json() const {
    JsonWriter w;
    to_json(w, m->table);
    return w.str();
}

} // namespace pmf
