// Reads a LAS file with copc.js, a reader aeroscan did not write, and prints
// what the tests compare with what aeroscan meant to write: the header, the
// CRS's WKT and a few points in world coordinates with their colours.
//
//   node web/tools/las_info.mjs FILE.las [N]
import { readFileSync } from 'node:fs';
import { createRequire } from 'node:module';

const require = createRequire(import.meta.url);
const { Las } = require('copc');

const [, , path, count = '5'] = process.argv;
if (!path) {
  console.error('usage: node las_info.mjs FILE.las [N]');
  process.exit(2);
}
const file = new Uint8Array(readFileSync(path));
const header = Las.Header.parse(file.slice(0, 375));
const getter = async (begin, end) => file.slice(begin, end);
const vlrs = await Las.Vlr.walk(getter, header);
const wktVlr = Las.Vlr.find(vlrs, 'LASF_Projection', 2112);
const wkt = wktVlr
  ? new TextDecoder()
      .decode(await Las.Vlr.fetch(getter, wktVlr))
      .replace(/\0+$/, '')
  : null;
const data = file.slice(header.pointDataOffset,
                        header.pointDataOffset + header.pointCount * header.pointDataRecordLength);
const view = Las.View.create(data, header);
const get = Object.fromEntries(
  ['X', 'Y', 'Z', 'Red', 'Green', 'Blue', 'ReturnNumber', 'NumberOfReturns'].map(
    (name) => [name, view.getter(name)]));
const points = [];
for (let i = 0; i < Math.min(Number(count), view.pointCount); ++i) {
  const p = {};
  for (const [name, g] of Object.entries(get)) p[name] = g(i);
  points.push(p);
}
console.log(JSON.stringify({
  version: `${header.majorVersion}.${header.minorVersion}`,
  pointDataRecordFormat: header.pointDataRecordFormat,
  pointDataRecordLength: header.pointDataRecordLength,
  pointCount: header.pointCount,
  viewPointCount: view.pointCount,
  globalEncoding: header.globalEncoding,
  scale: header.scale,
  offset: header.offset,
  min: header.min,
  max: header.max,
  wkt,
  points,
}));
