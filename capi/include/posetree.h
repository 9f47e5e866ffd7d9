/* posetree.h: the in-process C API (C99) over a posetree index, for engines and plug-ins.
 *
 * It answers the requests posetreed answers, with the daemon's own handler code, without sockets.
 * Every call returns a posetree_status; on failure posetree_last_message() says why. No C++ type,
 * exception or ownership crosses this header. Requests and results are structs whose first field
 * is struct_size: fill them with the matching _init() function, so that a caller built against an
 * older header keeps working when fields are appended (see the README's "ABI promise").
 *
 * Buffers: results go into arrays the caller owns (pointer + capacity); a call reports the number
 * of elements it needed, copies what fits and returns POSETREE_BUFFER_TOO_SMALL when one did not
 * fit. One handle may be queried from many threads at once; a query allocates no memory once
 * each of the handle's workspaces has served one (raw windows and Recluster aside).
 */
#ifndef POSETREE_H
#define POSETREE_H

#include <stddef.h>
#include <stdint.h>

#if defined(_WIN32)
#define POSETREE_API __declspec(dllimport)
#elif defined(__GNUC__)
#define POSETREE_API __attribute__((visibility("default")))
#else
#define POSETREE_API
#endif

#ifdef __cplusplus
extern "C" {
#endif

/* The API version: the major (this value / 10000) changes only with an incompatible change. */
#define POSETREE_API_VERSION 10000

/* Status codes 0..63 are the daemon protocol's StatusCode values; 64 and up are the C API's. */
typedef enum posetree_status {
  POSETREE_OK = 0,
  POSETREE_MALFORMED = 1,        /* a request the handler could not read */
  POSETREE_OVERSIZED = 2,        /* a list, window or reply beyond the limits */
  POSETREE_UNKNOWN_REQUEST = 3,  /* a request kind this library does not know */
  POSETREE_OUT_OF_RANGE = 4,     /* a clip, frame, node or exemplar the index does not have */
  POSETREE_INVALID_ARGUMENT = 5, /* a value that makes no sense (NaN, k = 0, damping 1.2, NULL) */
  POSETREE_UNAVAILABLE = 6,      /* the index lacks what the request needs (e.g. codes) */
  POSETREE_INTERNAL = 7,         /* a bug, out of memory, or a Recluster past its timeout */
  POSETREE_BUSY = 8,
  POSETREE_BAD_INDEX = 64,        /* the file could not be opened, mapped or verified */
  POSETREE_BUFFER_TOO_SMALL = 65, /* an output array was shorter than the result: see counts */
  POSETREE_INVALID_HANDLE = 66    /* a NULL handle or a struct_size this library cannot read */
} posetree_status;

/* The calling thread's message for its last call that did not return POSETREE_OK. */
POSETREE_API const char* posetree_last_message(void);
/* A status's name ("out of range", ...); never NULL. */
POSETREE_API const char* posetree_status_name(posetree_status status);
/* POSETREE_API_VERSION of the library actually loaded. */
POSETREE_API uint32_t posetree_api_version(void);

/* ---- shared types (laid out as the protocol's structs) ---- */

/* A frame of a clip: `clip` indexes the clip table, `frame` counts from the clip's start. */
typedef struct posetree_frame_ref {
  uint32_t clip;
  uint32_t frame;
} posetree_frame_ref;

/* One KNN result; distance is the squared ELS distance between codes. */
typedef struct posetree_match {
  uint32_t clip;
  uint32_t frame;
  float distance;
} posetree_match;

/* Frames [start, end) of a clip, and the one that stands for them. */
typedef struct posetree_segment {
  uint32_t clip;
  uint32_t start;
  uint32_t end;
  uint32_t centre;
} posetree_segment;

/* ---- the handle ---- */

typedef struct posetree_index posetree_index;

typedef struct posetree_open_options {
  size_t struct_size;
  /* Queries that can run at once; more wait for a free workspace. 0: the hardware threads. */
  uint32_t max_concurrent_queries;
  uint32_t reserved;
} posetree_open_options;
POSETREE_API void posetree_open_options_init(posetree_open_options* options);

/* Maps `path` read-only, verifies every checksum and its contents; options may be NULL. */
POSETREE_API posetree_status posetree_open(const char* path, const posetree_open_options* options,
                                           posetree_index** out);
/* Closes the handle (NULL is fine); no query may be running on it. */
POSETREE_API void posetree_close(posetree_index* index);

/* ---- what the index holds (answered once, at open; strings live until close) ---- */

typedef struct posetree_info {
  size_t struct_size;
  uint64_t frame_count;
  double fps;
  uint32_t exemplar_count;
  uint32_t clip_count;
  uint32_t code_dimension;
  uint32_t window_frames; /* the encoder's window (a raw KNN window's frames) */
  uint32_t has_codes;     /* 0 or 1 */
  uint32_t protocol_version;
  const char* build_id;
  const char* metadata_json; /* build parameters, tool version, skeleton, ... */
  const char* limits_json;   /* the bounds on k, lists and windows */
  const char* const* tags;   /* every clip tag of the index, sorted (filters name them) */
  size_t tag_count;
} posetree_info;
POSETREE_API void posetree_info_init(posetree_info* info);
POSETREE_API posetree_status posetree_get_info(const posetree_index* index, posetree_info* out);

typedef struct posetree_clip_info {
  size_t struct_size;
  const char* name;
  const char* source;
  uint64_t first_frame; /* in the library's frame numbering */
  uint32_t frame_count;
  uint32_t reserved;
  const char* const* tags; /* the clip's tags, sorted */
  size_t tag_count;
  uint32_t mirrored;   /* 1: a left/right mirror that posetree-build --mirror added */
  int32_t mirror_clip; /* its counterpart (the mirror, or the original), same frames; -1: none */
} posetree_clip_info;
POSETREE_API void posetree_clip_info_init(posetree_clip_info* info);
POSETREE_API posetree_status posetree_get_clip_info(const posetree_index* index, uint32_t clip,
                                                    posetree_clip_info* out);

/* Which tree: none of its fields is used yet (the whole tree; a later version may address a
 * level or group of the hierarchy here). NULL asks for the whole tree. */
typedef struct posetree_tree_request {
  size_t struct_size;
  uint64_t reserved;
} posetree_tree_request;
/* The tree; every array lives until close. */
typedef struct posetree_tree {
  size_t struct_size;
  uint32_t leaf_count; /* leaves 0..leaf_count-1 are the exemplars */
  uint32_t node_count;
  uint32_t edge_count;
  int32_t root;                             /* the inner node regions hang from */
  const int32_t* edges;                     /* edge_count x (a, b) */
  const posetree_frame_ref* leaf_exemplars; /* leaf i -> its exemplar frame */
  const float* layout;                      /* node_count x (x, y) */
  const int32_t* parent;                    /* per node, from root; -1 for the root */
} posetree_tree;
POSETREE_API void posetree_tree_request_init(posetree_tree_request* request);
POSETREE_API void posetree_tree_init(posetree_tree* tree);
POSETREE_API posetree_status posetree_get_tree(const posetree_index* index,
                                               const posetree_tree_request* request,
                                               posetree_tree* out);

/* ---- queries: a request struct in, a result struct with caller buffers out ---- */

typedef struct posetree_center_request {
  size_t struct_size;
  int32_t exemplar;
  uint32_t reserved;
} posetree_center_request;
typedef struct posetree_center_result {
  size_t struct_size;
  uint16_t* edge_counts; /* per exemplar, its edge count from the selected one */
  size_t edge_count_capacity;
  size_t edge_count_count; /* out: the exemplar count */
  uint32_t max_edge_count; /* out */
  uint32_t reserved;
} posetree_center_result;
POSETREE_API void posetree_center_request_init(posetree_center_request* request);
POSETREE_API void posetree_center_result_init(posetree_center_result* result);
POSETREE_API posetree_status posetree_center_view(posetree_index* index,
                                                  const posetree_center_request* request,
                                                  posetree_center_result* result);

typedef enum posetree_mirroring {
  POSETREE_MIRRORING_BOTH = 0,
  POSETREE_MIRRORING_UNMIRRORED = 1,
  POSETREE_MIRRORING_MIRRORED = 2
} posetree_mirroring;
/* Which frames a request may use: those of clips that carry every include tag and none of the
 * exclude tags (posetree_info's tags), less the excluded ranges. NULL, or every count 0: all. */
typedef struct posetree_frame_range {
  uint32_t clip;
  uint32_t start; /* first frame, within the clip */
  uint32_t end;   /* one past the last */
} posetree_frame_range;
typedef struct posetree_filter {
  size_t struct_size;
  const char* const* include_tags;
  size_t include_tag_count;
  const char* const* exclude_tags;
  size_t exclude_tag_count;
  const posetree_frame_range* excluded_ranges;
  size_t excluded_range_count;
  uint32_t mirroring; /* a posetree_mirroring (an index built with --mirror) */
  uint32_t reserved;
} posetree_filter;
POSETREE_API void posetree_filter_init(posetree_filter* filter);

typedef struct posetree_region_request {
  size_t struct_size;
  const int32_t* nodes; /* tree nodes: leaves, or inner nodes standing for their subtree */
  size_t node_count;
  uint32_t min_length;           /* drop segments shorter than this many frames (default 1) */
  uint32_t limit;                /* at most this many segments (default 10000) */
  const posetree_filter* filter; /* segments of the allowed frames only; NULL: all */
} posetree_region_request;
typedef struct posetree_region_result {
  size_t struct_size;
  posetree_segment* segments;
  size_t segment_capacity;
  size_t segment_count; /* out: segments in the answer (at most `limit`) */
  int32_t* exemplars;
  size_t exemplar_capacity;
  size_t exemplar_count;   /* out: exemplars in the region */
  uint64_t total_frames;   /* out */
  uint32_t total_segments; /* out: all segments, whatever the limit */
  uint32_t reserved;
} posetree_region_result;
POSETREE_API void posetree_region_request_init(posetree_region_request* request);
POSETREE_API void posetree_region_result_init(posetree_region_result* result);
POSETREE_API posetree_status posetree_region(posetree_index* index,
                                             const posetree_region_request* request,
                                             posetree_region_result* result);

typedef enum posetree_knn_query {
  POSETREE_KNN_FRAME = 0, /* a frame of the index */
  POSETREE_KNN_CODE = 1,  /* a code (info.code_dimension floats) */
  POSETREE_KNN_WINDOW = 2 /* raw 16-joint positions, frames x 16 x 3, Y up, any unit */
} posetree_knn_query;
typedef enum posetree_scope {
  POSETREE_SCOPE_LIBRARY = 0,
  POSETREE_SCOPE_REGION = 1, /* only frames whose exemplar is below region_nodes */
  POSETREE_SCOPE_MOTIONS = 2 /* only the given motions */
} posetree_scope;
typedef struct posetree_knn_request {
  size_t struct_size;
  uint32_t query; /* a posetree_knn_query */
  uint32_t k;     /* default 10 */
  posetree_frame_ref frame;
  const float* code;
  size_t code_count;
  const float* window; /* window_frames x 48 floats */
  size_t window_frames;
  float window_fps; /* default 30 */
  uint32_t scope;   /* a posetree_scope */
  const int32_t* region_nodes;
  size_t region_node_count;
  const posetree_frame_ref* motions;
  size_t motion_count;
  int32_t min_gap; /* frames between two results of one clip; -1 (default): one window */
  uint32_t exact;  /* 1: scan every code even where the index has KNN's lists */
  const posetree_filter* filter; /* rank only the allowed frames (always exactly); NULL: all */
} posetree_knn_request;
typedef struct posetree_knn_result {
  size_t struct_size;
  posetree_match* matches;
  size_t match_capacity;
  size_t match_count; /* out */
  float* query_code;  /* may be NULL: the query's code is then not copied */
  size_t query_code_capacity;
  size_t query_code_count; /* out */
  uint64_t candidates;     /* out: frames ranked */
  /* May be NULL; else match_capacity flags, out: 1 where match i is of a left/right mirror
   * (posetree-build --mirror), 0 where not (every 0 in an index without mirrors). */
  uint8_t* mirrored;
} posetree_knn_result;
POSETREE_API void posetree_knn_request_init(posetree_knn_request* request);
POSETREE_API void posetree_knn_result_init(posetree_knn_result* result);
POSETREE_API posetree_status posetree_knn(posetree_index* index,
                                          const posetree_knn_request* request,
                                          posetree_knn_result* result);

/* Affinity Propagation over motions (or a region's segment centres) with -|z_a - z_b|^2. */
typedef struct posetree_recluster_request {
  size_t struct_size;
  const posetree_frame_ref* motions; /* or none, to take the region's segment centres */
  size_t motion_count;
  const int32_t* region_nodes;
  size_t region_node_count;
  double preference_factor; /* default 1: preference = factor x median similarity ... */
  double preference;        /* ... unless has_preference */
  uint32_t has_preference;
  uint32_t min_length;       /* default 1 */
  double damping;            /* default 0.5 */
  uint32_t max_iter;         /* default 200 */
  uint32_t convergence_iter; /* default 15 */
  uint32_t timeout_ms;       /* stop with POSETREE_INTERNAL after this long; 0: no limit */
  uint32_t reserved;
  const posetree_filter* filter; /* cluster only the allowed motions; NULL: all */
} posetree_recluster_request;
typedef struct posetree_recluster_result {
  size_t struct_size;
  posetree_frame_ref* motions; /* the motions clustered */
  uint32_t* labels;            /* per motion, its cluster */
  size_t motion_capacity;      /* of both motions and labels */
  size_t motion_count;         /* out */
  uint32_t* cluster_exemplars; /* per cluster, its exemplar's index into motions */
  size_t cluster_capacity;
  size_t cluster_count; /* out */
  double preference;    /* out: the preference used */
  uint32_t iterations;  /* out */
  uint32_t converged;   /* out: 0 or 1 */
} posetree_recluster_result;
POSETREE_API void posetree_recluster_request_init(posetree_recluster_request* request);
POSETREE_API void posetree_recluster_result_init(posetree_recluster_result* result);
POSETREE_API posetree_status posetree_recluster(posetree_index* index,
                                                const posetree_recluster_request* request,
                                                posetree_recluster_result* result);

/* 16-joint positions (48 floats a frame) of chosen frames. */
typedef struct posetree_poses_request {
  size_t struct_size;
  const posetree_frame_ref* frames;
  size_t frame_count;
} posetree_poses_request;
/* 16-joint positions of a run of one clip's frames, clipped to its end. */
typedef struct posetree_clip_request {
  size_t struct_size;
  uint32_t clip;
  uint32_t start;
  uint32_t count; /* default 0xFFFFFFFF: to the clip's end */
  uint32_t reserved;
} posetree_clip_request;
typedef struct posetree_positions_result {
  size_t struct_size;
  float* positions;         /* frames x 16 x 3 */
  size_t position_capacity; /* floats */
  size_t position_count;    /* out: floats */
  double fps;               /* out (clip requests) */
} posetree_positions_result;
POSETREE_API void posetree_poses_request_init(posetree_poses_request* request);
POSETREE_API void posetree_clip_request_init(posetree_clip_request* request);
POSETREE_API void posetree_positions_result_init(posetree_positions_result* result);
POSETREE_API posetree_status posetree_poses(posetree_index* index,
                                            const posetree_poses_request* request,
                                            posetree_positions_result* result);
POSETREE_API posetree_status posetree_clip(posetree_index* index,
                                           const posetree_clip_request* request,
                                           posetree_positions_result* result);

#ifdef __cplusplus
}
#endif

#endif /* POSETREE_H */
