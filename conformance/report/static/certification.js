/* Open the case a matrix cell links to (its <details>) and scroll to it. */
function openTarget(){var id=decodeURIComponent(location.hash.slice(1));var e=id&&document.getElementById(id);
if(e&&e.tagName==='DETAILS'){e.open=true;e.scrollIntoView({block:'start'});}}
window.addEventListener('hashchange',openTarget);document.addEventListener('DOMContentLoaded',openTarget);
