// Runs the Khronos glTF-Validator on each file given; exits 1 if any has an
// error. Usage: node gltf_validate.js VALIDATOR_DIR FILE...
'use strict';
const fs = require('fs');
const path = require('path');
const validator = require(path.resolve(process.argv[2], 'gltf-validator'));

async function check(file) {
  const bytes = new Uint8Array(fs.readFileSync(file));
  const report = await validator.validateBytes(bytes, {
    uri: path.basename(file),
    maxIssues: 100,
    externalResourceFunction: (uri) =>
      new Promise((resolve, reject) => {
        fs.readFile(path.resolve(path.dirname(file), decodeURIComponent(uri)), (err, data) =>
          err ? reject(err.toString()) : resolve(new Uint8Array(data)));
      }),
  });
  const n = report.issues.numErrors;
  console.log(`${file}: ${n} errors, ${report.issues.numWarnings} warnings`);
  for (const m of report.issues.messages)
    if (m.severity === 0) console.log(`  ${m.code} ${m.pointer || ''}: ${m.message}`);
  return n;
}

(async () => {
  let errors = 0;
  for (const f of process.argv.slice(3)) errors += await check(f);
  process.exit(errors > 0 ? 1 : 0);
})().catch((e) => { console.error(e); process.exit(2); });
