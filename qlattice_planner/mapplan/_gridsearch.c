/* Goal-directed grid search of the cost-to-go (see qlattice_planner/mapplan/costtogo.py).
 *
 * One function, search(free, cell_cost, cost_weight, connectivity, sources, start, factor,
 * margin, should_stop, poll, dist, next): an A* from the goal cells toward the start cell
 * over the 8- or 16-connected grid moves (no corner cutting), keyed by f = g + the
 * free-space grid distance to the start (metric16/metric8: consistent, a move costs at
 * least its length). Once the start is settled it goes on until f exceeds
 * factor * g(start) + margin, so every cell of a path from the start to the goal of cost up
 * to that bound is settled with its exact distance. should_stop is called every `poll`
 * settled cells; a true answer ends the search (status 1). No dependency beyond Python's C
 * API: buffers in, the distances and next cells written into the caller's arrays.
 */
#define PY_SSIZE_T_CLEAN
#include <Python.h>
#include <math.h>
#include <stdint.h>
#include <stdlib.h>
#include <string.h>

/* Border of blocked cells around the grid: a move of up to 2 cells needs no bounds check. */
#define PAD 2
#define SQRT2 1.4142135623730951
#define SQRT5 2.23606797749979

typedef struct {
    double f;
    int64_t cell;
} Entry;

typedef struct {
    Entry *data;
    Py_ssize_t size, cap;
} Heap;

static int less(const Entry *a, const Entry *b) {
    return a->f < b->f || (a->f == b->f && a->cell < b->cell);
}

static int heap_push(Heap *h, double f, int64_t cell) {
    if (h->size == h->cap) {
        Py_ssize_t cap = h->cap ? 2 * h->cap : 1024;
        Entry *d = (Entry *)realloc(h->data, (size_t)cap * sizeof(Entry));
        if (!d) return -1;
        h->data = d;
        h->cap = cap;
    }
    Py_ssize_t i = h->size++;
    Entry e = {f, cell};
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

/* (dx, dy, via cells) of the moves, both directions, as in mapplan/costtogo.py. */
typedef struct {
    int dx, dy, nvia;
    int via[2][2];
    double length;
} Move;

static int build_moves(int connectivity, Move *out) {
    static const int base[8][6] = {
        /* dx, dy, nvia, via0x, via0y, unused */
        {1, 0, 0, 0, 0, 0}, {0, 1, 0, 0, 0, 0}, {1, 1, 2, 0, 0, 0}, {1, -1, 2, 0, 0, 0},
        {2, 1, 2, 0, 0, 0}, {1, 2, 2, 0, 0, 0}, {2, -1, 2, 0, 0, 0}, {1, -2, 2, 0, 0, 0}};
    static const int vias[8][2][2] = {
        {{0, 0}, {0, 0}}, {{0, 0}, {0, 0}}, {{1, 0}, {0, 1}}, {{1, 0}, {0, -1}},
        {{1, 0}, {1, 1}}, {{0, 1}, {1, 1}}, {{1, 0}, {1, -1}}, {{0, -1}, {1, -1}}};
    int n = connectivity == 16 ? 8 : 4, k = 0;
    for (int m = 0; m < n; m++) {
        for (int sign = 1; sign >= -1; sign -= 2) {
            Move mv;
            mv.dx = sign * base[m][0];
            mv.dy = sign * base[m][1];
            mv.nvia = base[m][2];
            for (int v = 0; v < 2; v++) {
                mv.via[v][0] = sign * vias[m][v][0];
                mv.via[v][1] = sign * vias[m][v][1];
            }
            mv.length = hypot((double)mv.dx, (double)mv.dy);
            out[k++] = mv;
        }
    }
    return k;
}

/* The free-space distance of the grid moves (their polygonal norm): the length of the
 * cheapest move combination from (0, 0) to (dx, dy) without obstacles. A norm, so
 * consistent; a move costs at least its length, so a lower bound of every path. */
static double metric16(int64_t dx, int64_t dy) {
    double a = (double)(dx < 0 ? -dx : dx), b = (double)(dy < 0 ? -dy : dy);
    if (b > a) {
        double t = a;
        a = b;
        b = t;
    }
    if (2.0 * b <= a) return b * SQRT5 + (a - 2.0 * b);        /* (2, 1) and (1, 0) */
    return (a - b) * SQRT5 + (2.0 * b - a) * SQRT2;             /* (2, 1) and (1, 1) */
}

static double metric8(int64_t dx, int64_t dy) {
    double a = (double)(dx < 0 ? -dx : dx), b = (double)(dy < 0 ? -dy : dy);
    return a > b ? (a - b) + b * SQRT2 : (b - a) + a * SQRT2;
}

static PyObject *search(PyObject *self, PyObject *args) {
    Py_buffer free_buf, cost_buf, src_buf, dist_buf, next_buf, lower_buf;
    PyObject *cost_obj, *should_stop, *lower_obj;
    double cost_weight, factor, margin;
    int connectivity, height, width;
    Py_ssize_t start, poll;
    (void)self;
    if (!PyArg_ParseTuple(args, "y*iiOdiy*nddOnw*w*O", &free_buf, &height, &width, &cost_obj,
                          &cost_weight, &connectivity, &src_buf, &start, &factor, &margin,
                          &should_stop, &poll, &dist_buf, &next_buf, &lower_obj))
        return NULL;
    const uint8_t *free_ = (const uint8_t *)free_buf.buf;
    const double *cost = NULL;
    int have_cost = 0, have_lower = 0;
    double *lower = NULL;
    Py_ssize_t n = (Py_ssize_t)height * width;
    PyObject *result = NULL;
    double *dist = NULL;
    int64_t *next = NULL;
    uint8_t *done = NULL, *pfree = NULL;
    Heap heap = {NULL, 0, 0};
    if (cost_obj != Py_None) {
        if (PyObject_GetBuffer(cost_obj, &cost_buf, PyBUF_SIMPLE) < 0) goto fail_args;
        have_cost = 1;
        cost = (const double *)cost_buf.buf;
        if (cost_buf.len != n * (Py_ssize_t)sizeof(double)) {
            PyErr_SetString(PyExc_ValueError, "cell_cost does not match the grid");
            goto fail;
        }
    }
    if (lower_obj != Py_None) {
        if (PyObject_GetBuffer(lower_obj, &lower_buf, PyBUF_WRITABLE) < 0) goto fail;
        have_lower = 1;
        lower = (double *)lower_buf.buf;
        if (lower_buf.len != n * (Py_ssize_t)sizeof(double)) {
            PyErr_SetString(PyExc_ValueError, "lower does not match the grid");
            goto fail;
        }
    }
    if (free_buf.len != n || dist_buf.len != n * (Py_ssize_t)sizeof(double)
        || next_buf.len != n * (Py_ssize_t)sizeof(int64_t) || src_buf.len % (Py_ssize_t)sizeof(int64_t) != 0 || poll < 1
        || (connectivity != 8 && connectivity != 16)) {
        PyErr_SetString(PyExc_ValueError, "bad grid search arguments");
        goto fail;
    }
    Move moves[16];
    int n_moves = build_moves(connectivity, moves);
    dist = (double *)dist_buf.buf;
    next = (int64_t *)next_buf.buf;
    int64_t pw = width + 2 * PAD;
    done = (uint8_t *)calloc((size_t)n, 1);
    pfree = (uint8_t *)calloc((size_t)(height + 2 * PAD) * (size_t)pw, 1);
    if (!done || !pfree) {
        PyErr_NoMemory();
        goto fail;
    }
    for (Py_ssize_t i = 0; i < n; i++) {
        dist[i] = INFINITY;
        next[i] = -1;
    }
    for (int y = 0; y < height; y++)
        memcpy(pfree + (int64_t)(y + PAD) * pw + PAD, free_ + (int64_t)y * width, (size_t)width);
    int64_t off[16], via_off[16][2];
    for (int m = 0; m < n_moves; m++) {
        off[m] = (int64_t)moves[m].dy * pw + moves[m].dx;
        for (int k = 0; k < 2; k++)
            via_off[m][k] = (int64_t)moves[m].via[k][1] * pw + moves[m].via[k][0];
    }
    const int64_t *sources = (const int64_t *)src_buf.buf;
    Py_ssize_t n_src = src_buf.len / (Py_ssize_t)sizeof(int64_t);
    int sx = 0, sy = 0, directed = start >= 0 && start < n;
    if (directed) {
        sx = (int)(start % width);
        sy = (int)(start / width);
    }
#define PI(cell) (directed ? (connectivity == 16 ? metric16((cell) % width - sx, (cell) / width - sy) : metric8((cell) % width - sx, (cell) / width - sy)) : 0.0)
    for (Py_ssize_t k = 0; k < n_src; k++) {
        int64_t s = sources[k];
        if (s < 0 || s >= n || !free_[s] || dist[s] == 0.0) continue;
        dist[s] = 0.0;
        if (heap_push(&heap, PI(s), s) < 0) {
            PyErr_NoMemory();
            goto fail;
        }
    }
    double bound = INFINITY, last_f = 0.0;
    int status = 0;
    Py_ssize_t settled = 0;
    while (heap.size > 0) {
        Entry e = heap_pop(&heap);
        int64_t u = e.cell;
        if (done[u]) continue;
        if (e.f > bound) {
            last_f = e.f;
            break;
        }
        last_f = e.f;
        done[u] = 1;
        double g = dist[u];
        if (directed && u == start) bound = factor * g + margin;
        if (++settled % poll == 0 && should_stop != Py_None) {
            PyObject *r = PyObject_CallNoArgs(should_stop);
            if (!r) goto fail;
            int stop = PyObject_IsTrue(r);
            Py_DECREF(r);
            if (stop < 0) goto fail;
            if (stop) {
                status = 1;
                break;
            }
        }
        int64_t pu = (u / width + PAD) * pw + u % width + PAD;
        for (int m = 0; m < n_moves; m++) {
            const Move *mv = &moves[m];
            int64_t pv = pu + off[m];
            if (!pfree[pv]) continue;
            int64_t v = u + (int64_t)mv->dy * width + mv->dx;
            if (done[v]) continue;
            if (mv->nvia && (!pfree[pu + via_off[m][0]] || !pfree[pu + via_off[m][1]])) continue;
            double w = mv->length;
            if (have_cost) w = w + cost_weight * w * 0.5 * (cost[u] + cost[v]);
            double ng = g + w;
            if (ng < dist[v]) {
                double f = ng + PI(v);
                if (f > bound) continue;   /* never settled: not worth a heap entry */
                dist[v] = ng;
                next[v] = u;
                if (heap_push(&heap, f, v) < 0) {
                    PyErr_NoMemory();
                    goto fail;
                }
            }
        }
    }
    /* every unsettled cell has g + metric > bound once the start is settled (those pushed,
     * those pruned, and by consistency those behind them); else, exhausted, it is unreachable */
    if (status == 0) last_f = isfinite(bound) ? bound : INFINITY;
    for (Py_ssize_t i = 0; i < n; i++) {
        if (!done[i]) {
            dist[i] = INFINITY;
            next[i] = -1;
        }
    }
    if (have_lower) {  /* a lower bound of every cell's distance, exact where settled */
        int bounded = status == 0 && isfinite(last_f);
        for (Py_ssize_t i = 0; i < n; i++) {
            if (done[i] || !bounded) {
                lower[i] = dist[i];
            } else {
                double b = last_f - PI((int64_t)i);
                lower[i] = b > 0.0 ? b : 0.0;
            }
        }
    }
#undef PI
    result = Py_BuildValue("(idn)", status, last_f, settled);
fail:
    free(done);
    free(pfree);
    if (have_lower) PyBuffer_Release(&lower_buf);
    free(heap.data);
    if (have_cost) PyBuffer_Release(&cost_buf);
fail_args:
    PyBuffer_Release(&dist_buf);
    PyBuffer_Release(&next_buf);
    PyBuffer_Release(&free_buf);
    PyBuffer_Release(&src_buf);
    return result;
}

static PyMethodDef methods[] = {
    {"search", search, METH_VARARGS,
     "search(free, height, width, cell_cost, cost_weight, connectivity, sources, start, "
     "factor, margin, should_stop, poll, dist out, next out) -> (status, last f, settled)"},
    {NULL, NULL, 0, NULL}};

static struct PyModuleDef module = {PyModuleDef_HEAD_INIT, "_gridsearch",
                                    "Compiled goal-directed grid search (costtogo.py).", -1,
                                    methods, NULL, NULL, NULL, NULL};

PyMODINIT_FUNC PyInit__gridsearch(void) { return PyModule_Create(&module); }
