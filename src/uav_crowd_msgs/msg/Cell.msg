# A grid cell. x, y in cells, 0 <= x, y < grid size; north is +y.
int32 x
int32 y
