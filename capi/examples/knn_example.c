/* The C API as an engine plug-in would use it: open an index once, then per character and frame
 * ask for the nearest motions into buffers it owns, and read poses of the best match.
 * usage: posetree_c_example INDEX [CLIP FRAME] */
#include <stdio.h>
#include <stdlib.h>

#include "posetree.h"

/* Prints what failed and why, and returns 1. */
static int report(const char* what, posetree_status status) {
  fprintf(stderr, "%s: %s: %s\n", what, posetree_status_name(status), posetree_last_message());
  return 1;
}

int main(int argc, char** argv) {
  posetree_index* index = NULL;
  posetree_info info;
  posetree_clip_info clip;
  posetree_knn_request knn;
  posetree_knn_result found;
  posetree_match matches[8];
  posetree_poses_request poses;
  posetree_positions_result positions;
  float pose[48];
  posetree_status status;
  size_t i;

  if (argc != 2 && argc != 4) {
    fprintf(stderr, "usage: %s INDEX [CLIP FRAME]\n", argv[0]);
    return 2;
  }
  status = posetree_open(argv[1], NULL, &index);
  if (status != POSETREE_OK) return report("open", status);
  posetree_info_init(&info);
  posetree_get_info(index, &info);
  printf("index %s: %llu frames, %u clips, %u exemplars, %.0f fps\n", info.build_id,
         (unsigned long long)info.frame_count, info.clip_count, info.exemplar_count, info.fps);

  /* The 5 nearest motions to a frame of the index (the frame itself comes first). */
  posetree_knn_request_init(&knn);
  knn.query = POSETREE_KNN_FRAME;
  knn.frame.clip = argc == 4 ? (uint32_t)strtoul(argv[2], NULL, 10) : 0;
  knn.frame.frame = argc == 4 ? (uint32_t)strtoul(argv[3], NULL, 10) : 0;
  knn.k = 5;
  posetree_knn_result_init(&found);
  found.matches = matches;
  found.match_capacity = sizeof matches / sizeof matches[0];
  status = posetree_knn(index, &knn, &found);
  if (status != POSETREE_OK) {
    posetree_close(index);
    return report("knn", status);
  }
  printf("%zu nearest of %llu frames\n", found.match_count, (unsigned long long)found.candidates);
  for (i = 0; i < found.match_count; ++i) {
    posetree_clip_info_init(&clip);
    posetree_get_clip_info(index, matches[i].clip, &clip);
    printf("match %u:%u %s %.4f\n", matches[i].clip, matches[i].frame, clip.name,
           matches[i].distance);
  }

  /* The best match's pose: 16 joints x (x, y, z), Y up. */
  posetree_poses_request_init(&poses);
  {
    posetree_frame_ref best;
    best.clip = matches[0].clip;
    best.frame = matches[0].frame;
    poses.frames = &best;
    poses.frame_count = 1;
    posetree_positions_result_init(&positions);
    positions.positions = pose;
    positions.position_capacity = 48;
    status = posetree_poses(index, &poses, &positions);
  }
  if (status != POSETREE_OK) {
    posetree_close(index);
    return report("poses", status);
  }
  printf("best match's head at (%.3f, %.3f, %.3f)\n", pose[9], pose[10], pose[11]);

  /* A failure is a status and a message, never a crash: a clip the index does not have. */
  knn.frame.clip = info.clip_count;
  status = posetree_knn(index, &knn, &found);
  printf("clip %u: %s (%s)\n", info.clip_count, posetree_status_name(status),
         posetree_last_message());
  posetree_close(index);
  return status == POSETREE_OUT_OF_RANGE ? 0 : 1;
}
