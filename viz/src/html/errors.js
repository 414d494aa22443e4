// Every script error of the page, written into #errors and body[data-status="error"], so that
// a reader and a headless test both see it.
(function () {
  'use strict';
  var messages = [];
  function report(text) {
    messages.push(String(text));
    var show = function () {
      var box = document.getElementById('errors');
      if (box) {
        box.textContent = 'The viewer failed:\n' + messages.join('\n');
        box.hidden = false;
      }
      if (document.body) document.body.dataset.status = 'error';
    };
    if (document.body) show(); else document.addEventListener('DOMContentLoaded', show);
  }
  window.signbotReportError = report;
  window.addEventListener('error', function (e) {
    report((e.message || 'error') + (e.filename ? ' (line ' + e.lineno + ')' : ''));
  });
  window.addEventListener('unhandledrejection', function (e) { report(e.reason); });
  var consoleError = console.error;
  console.error = function () {
    report(Array.prototype.join.call(arguments, ' '));
    consoleError.apply(console, arguments);
  };
})();
