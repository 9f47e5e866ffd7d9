// "1 frame", "2 frames": a count with its noun in the number it takes.
export const counted = (n: number, one: string, many = `${one}s`) => `${n} ${n === 1 ? one : many}`;
