/* The lattice A*'s search loop (qlattice_planner/classical/lattice_astar.py, _search) in C.
 *
 * The same algorithm step for step as the Python loop, so that both give the same path,
 * cost and expansions: the open list is a binary heap ordered by (f, -g, state); a popped
 * entry whose g exceeds the best known by more than 1e-12 is stale; a goal state ends the
 * search when popped; the successors of (class c, cell i) are the primitive slots whose bit
 * is set in the cell's mask, in slot order, each costing its base cost plus weight times the
 * sum of its swept cells' costs (summed in the same order); a successor is kept when it
 * improves its best g by more than 1e-12. Every `poll` expansions stop(held) is called
 * (held: the states reached); a non-empty string ends the search with that reason.
 * Python's C API only: no dependency.
 */
#define PY_SSIZE_T_CLEAN
#include <Python.h>
#include <math.h>
#include <stdint.h>
#include <stdlib.h>
#include <string.h>

typedef struct {
    double f, negg;
    int64_t state;
} Entry;

typedef struct {
    Entry *data;
    Py_ssize_t size, cap;
} Heap;

static int less(const Entry *a, const Entry *b) {
    if (a->f != b->f) return a->f < b->f;
    if (a->negg != b->negg) return a->negg < b->negg;
    return a->state < b->state;
}

static int heap_push(Heap *h, Entry e) {
    if (h->size == h->cap) {
        Py_ssize_t cap = h->cap ? 2 * h->cap : 4096;
        Entry *d = (Entry *)realloc(h->data, (size_t)cap * sizeof(Entry));
        if (!d) return -1;
        h->data = d;
        h->cap = cap;
    }
    Py_ssize_t i = h->size++;
    while (i > 0) {
        Py_ssize_t p = (i - 1) / 2;
        if (!less(&e, &h->data[p])) break;
        h->data[i] = h->data[p];
        i = p;
    }
    h->data[i] = e;
    return 0;
}

static Entry heap_pop(Heap *h) {
    Entry top = h->data[0];
    Entry last = h->data[--h->size];
    Py_ssize_t i = 0, n = h->size;
    for (;;) {
        Py_ssize_t c = 2 * i + 1;
        if (c >= n) break;
        if (c + 1 < n && less(&h->data[c + 1], &h->data[c])) c++;
        if (!less(&h->data[c], &last)) break;
        h->data[i] = h->data[c];
        i = c;
    }
    if (n > 0) h->data[i] = last;
    return top;
}

/* The best g of every state reached, with its parent: open addressing, linear probing. */
typedef struct {
    int64_t *keys;   /* -1: empty */
    double *g;
    int64_t *parent;
    int32_t *slot;
    Py_ssize_t cap, size;
} Table;

static uint64_t mix(int64_t key) {
    uint64_t x = (uint64_t)key;
    x ^= x >> 33;
    x *= 0xff51afd7ed558ccdULL;
    x ^= x >> 33;
    return x;
}

static int table_init(Table *t, Py_ssize_t cap) {
    t->cap = cap;
    t->size = 0;
    t->keys = (int64_t *)malloc((size_t)cap * sizeof(int64_t));
    t->g = (double *)malloc((size_t)cap * sizeof(double));
    t->parent = (int64_t *)malloc((size_t)cap * sizeof(int64_t));
    t->slot = (int32_t *)malloc((size_t)cap * sizeof(int32_t));
    if (!t->keys || !t->g || !t->parent || !t->slot) return -1;
    memset(t->keys, 0xff, (size_t)cap * sizeof(int64_t));
    return 0;
}

static void table_free(Table *t) {
    free(t->keys);
    free(t->g);
    free(t->parent);
    free(t->slot);
}

static Py_ssize_t table_find(const Table *t, int64_t key) {
    Py_ssize_t mask = t->cap - 1, i = (Py_ssize_t)(mix(key) & (uint64_t)mask);
    while (t->keys[i] != -1 && t->keys[i] != key) i = (i + 1) & mask;
    return i;
}

static int table_grow(Table *t) {
    Table bigger;
    if (table_init(&bigger, 2 * t->cap) < 0) {
        table_free(&bigger);
        return -1;
    }
    for (Py_ssize_t i = 0; i < t->cap; i++) {
        if (t->keys[i] == -1) continue;
        Py_ssize_t j = table_find(&bigger, t->keys[i]);
        bigger.keys[j] = t->keys[i];
        bigger.g[j] = t->g[i];
        bigger.parent[j] = t->parent[i];
        bigger.slot[j] = t->slot[i];
    }
    bigger.size = t->size;
    table_free(t);
    *t = bigger;
    return 0;
}

static uint32_t mask_at(const void *bits, int itemsize, Py_ssize_t k) {
    if (itemsize == 1) return ((const uint8_t *)bits)[k];
    if (itemsize == 2) return ((const uint16_t *)bits)[k];
    return ((const uint32_t *)bits)[k];
}

static PyObject *search(PyObject *self, PyObject *args) {
    Py_buffer bits_b, off_b, end_b, base_b, cptr_b, coff_b, h_b, goal_b;
    PyObject *cost_obj, *stop;
    int itemsize, n_classes, kmax;
    Py_ssize_t n_cells, s0, max_exp, poll;
    double weight;
    (void)self;
    if (!PyArg_ParseTuple(args, "y*iiniy*y*y*y*y*Ody*y*nnOn", &bits_b, &itemsize, &n_classes,
                          &n_cells, &kmax, &off_b, &end_b, &base_b, &cptr_b, &coff_b,
                          &cost_obj, &weight, &h_b, &goal_b, &s0, &max_exp, &stop, &poll))
        return NULL;
    PyObject *result = NULL;
    Py_buffer cost_b;
    int have_cost = 0;
    Heap heap = {NULL, 0, 0};
    Table best = {NULL, NULL, NULL, NULL, 0, 0};
    const double *cost = NULL;
    if (cost_obj != Py_None) {
        if (PyObject_GetBuffer(cost_obj, &cost_b, PyBUF_SIMPLE) < 0) goto release;
        have_cost = 1;
        cost = (const double *)cost_b.buf;
    }
    Py_ssize_t n_states = (Py_ssize_t)n_classes * n_cells;
    if ((itemsize != 1 && itemsize != 2 && itemsize != 4) || bits_b.len != n_states * itemsize
        || h_b.len != n_cells * (Py_ssize_t)sizeof(double) || goal_b.len != n_states
        || off_b.len != (Py_ssize_t)n_classes * kmax * (Py_ssize_t)sizeof(int64_t)
        || poll < 1 || s0 < 0 || s0 >= n_states
        || (have_cost && cost_b.len != n_cells * (Py_ssize_t)sizeof(double))) {
        PyErr_SetString(PyExc_ValueError, "bad lattice search arguments");
        goto fail;
    }
    const int64_t *move_off = (const int64_t *)off_b.buf, *move_end = (const int64_t *)end_b.buf;
    const double *move_base = (const double *)base_b.buf;
    const int64_t *cptr = (const int64_t *)cptr_b.buf, *coff = (const int64_t *)coff_b.buf;
    const double *h = (const double *)h_b.buf;
    const uint8_t *goal = (const uint8_t *)goal_b.buf;
    if (table_init(&best, 1 << 16) < 0) {
        PyErr_NoMemory();
        goto fail;
    }
    Py_ssize_t at = table_find(&best, s0);
    best.keys[at] = s0;
    best.g[at] = 0.0;
    best.parent[at] = -1;
    best.slot[at] = -1;
    best.size = 1;
    Entry first = {h[s0 % n_cells], 0.0, s0};
    if (heap_push(&heap, first) < 0) {
        PyErr_NoMemory();
        goto fail;
    }
    Py_ssize_t expansions = 0;
    PyObject *reason = NULL;   /* new reference when the search stopped */
    int64_t found = -1;
    double found_g = INFINITY;
    while (heap.size > 0) {
        Entry e = heap_pop(&heap);
        int64_t s = e.state;
        double g = -e.negg;
        Py_ssize_t bs = table_find(&best, s);
        if (g > best.g[bs] + 1e-12) continue;
        if (goal[s]) {
            found = s;
            found_g = g;
            break;
        }
        expansions++;
        if (expansions > max_exp) {
            reason = PyUnicode_FromString("max_expansions");
            if (!reason) goto fail;
            break;
        }
        if (expansions % poll == 0) {
            PyObject *r = PyObject_CallFunction(stop, "n", best.size);
            if (!r) goto fail;
            int truth = PyObject_IsTrue(r);
            if (truth < 0) {
                Py_DECREF(r);
                goto fail;
            }
            if (truth) {
                reason = r;
                break;
            }
            Py_DECREF(r);
        }
        int64_t c = s / n_cells, i = s % n_cells;
        uint32_t m = mask_at(bits_b.buf, itemsize, (Py_ssize_t)s);
        for (int k = 0; m && k < kmax; k++, m >>= 1) {
            if (!(m & 1u)) continue;
            Py_ssize_t slot = (Py_ssize_t)c * kmax + k;
            double step = move_base[slot];
            if (have_cost) {
                double acc = 0.0;
                for (int64_t q = cptr[slot]; q < cptr[slot + 1]; q++) acc += cost[i + coff[q]];
                step += weight * acc;
            }
            int64_t j = i + move_off[slot];
            int64_t t = move_end[slot] * n_cells + j;
            double ng = g + step;
            Py_ssize_t bt = table_find(&best, t);
            double known = best.keys[bt] == -1 ? INFINITY : best.g[bt];
            if (ng < known - 1e-12) {
                if (best.keys[bt] == -1) {
                    if (2 * (best.size + 1) > best.cap) {
                        if (table_grow(&best) < 0) {
                            PyErr_NoMemory();
                            goto fail;
                        }
                        bt = table_find(&best, t);
                    }
                    best.keys[bt] = t;
                    best.size++;
                }
                best.g[bt] = ng;
                best.parent[bt] = s;
                best.slot[bt] = (int32_t)k;
                Entry ne = {ng + h[j], -ng, t};
                if (heap_push(&heap, ne) < 0) {
                    PyErr_NoMemory();
                    goto fail;
                }
            }
        }
    }
    PyObject *path = PyList_New(0);
    if (!path) {
        Py_XDECREF(reason);
        goto fail;
    }
    for (int64_t s = found; s >= 0;) {
        Py_ssize_t b = table_find(&best, s);
        if (best.parent[b] < 0) break;
        PyObject *pair = Py_BuildValue("(Li)", (long long)best.parent[b], (int)best.slot[b]);
        if (!pair || PyList_Append(path, pair) < 0) {
            Py_XDECREF(pair);
            Py_DECREF(path);
            Py_XDECREF(reason);
            goto fail;
        }
        Py_DECREF(pair);
        s = best.parent[b];
    }
    if (!reason) reason = PyUnicode_FromString("");
    if (reason)
        result = Py_BuildValue("(LdnNN)", (long long)found, found_g, expansions, reason, path);
    else
        Py_DECREF(path);
fail:
    free(heap.data);
    if (best.keys) table_free(&best);
    if (have_cost) PyBuffer_Release(&cost_b);
release:
    PyBuffer_Release(&bits_b);
    PyBuffer_Release(&off_b);
    PyBuffer_Release(&end_b);
    PyBuffer_Release(&base_b);
    PyBuffer_Release(&cptr_b);
    PyBuffer_Release(&coff_b);
    PyBuffer_Release(&h_b);
    PyBuffer_Release(&goal_b);
    return result;
}

static PyMethodDef methods[] = {
    {"search", search, METH_VARARGS,
     "search(bits, itemsize, classes, cells, slots, offsets, end classes, base costs, "
     "cell pointers, cell offsets, cell costs, weight, h, goals, start, max expansions, "
     "stop, poll) -> (goal state or -1, cost, expansions, stop reason, [(state, slot)])"},
    {NULL, NULL, 0, NULL}};

static struct PyModuleDef module = {PyModuleDef_HEAD_INIT, "_latticesearch",
                                    "Compiled lattice A* loop (lattice_astar.py).", -1,
                                    methods, NULL, NULL, NULL, NULL};

PyMODINIT_FUNC PyInit__latticesearch(void) { return PyModule_Create(&module); }
