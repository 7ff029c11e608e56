// What a panorama file is, read from its header before anything is decoded or allocated for it.

// The limits come from the bindings (`maxPixels`, `maxOpenWidth`), so the page and the pipeline
// cannot disagree.

function ascii(bytes, start, length) {
  return String.fromCharCode(...bytes.subarray(start, start + length));
}

function u32(bytes, at) {
  return ((bytes[at] << 24) | (bytes[at + 1] << 16) | (bytes[at + 2] << 8) | bytes[at + 3]) >>> 0;
}

function pngSize(bytes) {
  if (bytes.length < 33 || ascii(bytes, 12, 4) !== 'IHDR') {
    throw new Error('this PNG file is damaged: its header is missing');
  }
  const tail = ascii(bytes, Math.max(0, bytes.length - 12), 12);
  if (!tail.includes('IEND')) {
    throw new Error('this PNG file is truncated: it does not end with an IEND chunk');
  }
  return { type: 'image/png', width: u32(bytes, 16), height: u32(bytes, 20) };
}

function jpegSize(bytes) {
  let at = 2;
  let size = null;
  while (at + 4 <= bytes.length) {
    if (bytes[at] !== 0xff) throw new Error('this JPEG file is damaged: a marker is missing');
    const marker = bytes[at + 1];
    if (marker === 0xff) { at += 1; continue; }
    if (marker === 0xd8 || (marker >= 0xd0 && marker <= 0xd7) || marker === 0x01) { at += 2; continue; }
    const length = (bytes[at + 2] << 8) | bytes[at + 3];
    const isFrame = marker >= 0xc0 && marker <= 0xcf && ![0xc4, 0xc8, 0xcc].includes(marker);
    if (isFrame && at + 9 <= bytes.length) {
      size = { height: (bytes[at + 5] << 8) | bytes[at + 6], width: (bytes[at + 7] << 8) | bytes[at + 8] };
    }
    if (marker === 0xda) break; // start of scan: the entropy-coded data follows
    at += 2 + length;
  }
  if (!size) throw new Error('this JPEG file is damaged: it has no frame header');
  // The image ends with an end-of-image marker (some writers pad a few bytes after it).
  const tail = bytes.subarray(Math.max(0, bytes.length - 64));
  let ends = false;
  for (let i = 0; i + 1 < tail.length; i++) if (tail[i] === 0xff && tail[i + 1] === 0xd9) ends = true;
  if (!ends) throw new Error('this JPEG file is truncated: it has no end-of-image marker');
  return { type: 'image/jpeg', ...size };
}

const u32le = (bytes, at) => (bytes[at] | (bytes[at + 1] << 8) | (bytes[at + 2] << 16) | (bytes[at + 3] << 24)) >>> 0;
const u24le = (bytes, at) => bytes[at] | (bytes[at + 1] << 8) | (bytes[at + 2] << 16);

function webpSize(bytes) {
  // RIFF's length counts the bytes after its first 8; the first chunk holds the size.
  if (bytes.length < 30) throw new Error('this WebP file is damaged: its header is missing');
  if (u32le(bytes, 4) + 8 > bytes.length) throw new Error('this WebP file is truncated: it is shorter than its RIFF header says');
  const chunk = ascii(bytes, 12, 4);
  let width;
  let height;
  if (chunk === 'VP8X') {
    width = u24le(bytes, 24) + 1;
    height = u24le(bytes, 27) + 1;
  } else if (chunk === 'VP8L' && bytes[20] === 0x2f) {
    const bits = u32le(bytes, 21);
    width = (bits & 0x3fff) + 1;
    height = ((bits >>> 14) & 0x3fff) + 1;
  } else if (chunk === 'VP8 ' && bytes[23] === 0x9d && bytes[24] === 0x01 && bytes[25] === 0x2a) {
    width = (bytes[26] | (bytes[27] << 8)) & 0x3fff;
    height = (bytes[28] | (bytes[29] << 8)) & 0x3fff;
  } else {
    throw new Error('this WebP file is damaged: it has no image header');
  }
  return { type: 'image/webp', width, height };
}

/** The type and size of a PNG, JPEG or WebP file from its header, or an Error: not one of those, damaged, truncated. */
export function imageSize(bytes) {
  if (bytes.length >= 8 && bytes[0] === 0x89 && ascii(bytes, 1, 3) === 'PNG') return pngSize(bytes);
  if (bytes.length >= 3 && bytes[0] === 0xff && bytes[1] === 0xd8 && bytes[2] === 0xff) return jpegSize(bytes);
  if (bytes.length >= 12 && ascii(bytes, 0, 4) === 'RIFF' && ascii(bytes, 8, 4) === 'WEBP') return webpSize(bytes);
  throw new Error('not a PNG, JPEG, WebP, Radiance HDR or OpenEXR image');
}

/**
 * The type and size of a PNG, JPEG or WebP panorama, or an Error whose message says why the file is
 * refused: not PNG, JPEG or WebP, damaged, truncated, not 2:1 (unless `partial`: its metadata
 * places it in part of the sphere), or more than `maxPixels` pixels.
 */
export function inspectImage(bytes, { maxPixels, partial = false }) {
  const info = imageSize(bytes);
  const { width, height } = info;
  if (width === 0 || height === 0) throw new Error(`the image claims a size of ${width}×${height}`);
  if (width * height > maxPixels) {
    const h = Math.floor(Math.sqrt(maxPixels / 2));
    throw new Error(`the image is ${width}×${height}: this page accepts panoramas up to ${2 * h}×${h}`);
  }
  if (width !== 2 * height && !partial) {
    const ratio = (width / height).toFixed(2);
    const wider = width > 2 * height
      ? '; a wider one covers less than 180° from top to bottom, and placing it in the full sphere needs its photo-sphere XMP (GPano:FullPanoWidthPixels, FullPanoHeightPixels, CroppedAreaTopPixels, CroppedAreaImageHeightPixels), which it does not have'
      : '';
    throw new Error(
      `the image is ${width}×${height} (${ratio}:1): an equirectangular 360° panorama is exactly twice as wide as it is high${wider}`,
    );
  }
  return info;
}
